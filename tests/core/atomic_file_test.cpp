#include "aimpath/core/atomic_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "aimpath/core/error.hpp"
#include "aimpath/core/file_read.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace aimpath {
namespace {

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("aimpath_atomic_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static std::string read(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  std::size_t entries() const {
    return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
  }
  fs::path dir_;
};

TEST_F(AtomicFileTest, WritesWholeFile) {
  const fs::path p = dir_ / "out.txt";
  write_file_atomic(p, [](std::ostream& o) { o << "hello"; });
  EXPECT_EQ(read(p), "hello");
  EXPECT_EQ(entries(), 1u);  // no temporary left behind
}

TEST_F(AtomicFileTest, FailureKeepsOldFileAndLeavesNoTemporary) {
  const fs::path p = dir_ / "out.txt";
  write_file_atomic(p, [](std::ostream& o) { o << "old"; });
  EXPECT_THROW(write_file_atomic(p,
                                 [](std::ostream& o) {
                                   o << "partial";
                                   throw InputError("boom");
                                 }),
               InputError);
  EXPECT_EQ(read(p), "old");
  EXPECT_EQ(entries(), 1u);
}

TEST_F(AtomicFileTest, MissingFolderIsIoErrorNamingThePath) {
  const fs::path p = dir_ / "no" / "such" / "out.txt";
  try {
    write_file_atomic(p, [](std::ostream& o) { o << "x"; });
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(p));
}

// Several outputs as one: the second failing leaves the first destination's old content.
TEST_F(AtomicFileTest, SetFailureKeepsEveryOldFile) {
  const fs::path a = dir_ / "a.json", b = dir_ / "b.svg";
  write_file_atomic(a, [](std::ostream& o) { o << "old a"; });
  const AtomicOutput outputs[] = {
      {a, [](std::ostream& o) { o << "new a"; }},
      {b, [](std::ostream& o) {
         o << "half";
         throw IoError("disk full");
       }}};
  EXPECT_THROW(write_files_atomic(outputs), IoError);
  EXPECT_EQ(read(a), "old a");
  EXPECT_FALSE(fs::exists(b));
  EXPECT_EQ(entries(), 1u);
}

TEST_F(AtomicFileTest, SetWritesEveryFile) {
  const fs::path a = dir_ / "a.txt", b = dir_ / "b.txt";
  const AtomicOutput outputs[] = {{a, [](std::ostream& o) { o << "1"; }},
                                  {b, [](std::ostream& o) { o << "2"; }, false}};
  write_files_atomic(outputs);
  EXPECT_EQ(read(a), "1");
  EXPECT_EQ(read(b), "2");
  EXPECT_EQ(entries(), 2u);
}

// A device node of the memory devices (1, minor) in the test folder, so that a writer that
// replaced devices would replace this one, not the system's; /dev/<name> where the test
// may not make device nodes (not root), and renaming over it then fails anyway.
fs::path device(const fs::path& dir, const char* name, unsigned minor) {
  const fs::path node = dir / name;
  if (::mknod(node.c_str(), S_IFCHR | 0666, makedev(1, minor)) == 0) return node;
  return fs::path("/dev") / name;
}

// A device is written into as it is, never replaced by a regular file (renaming over
// /dev/null would replace it as root, and fails for anyone else).
TEST_F(AtomicFileTest, DeviceIsWrittenIntoAndStaysADevice) {
  const fs::path null = device(dir_, "null", 3), full = device(dir_, "full", 7);
  write_file_atomic(null, [](std::ostream& o) { o << "discarded"; });
  EXPECT_TRUE(fs::is_character_file(null));
  try {
    write_file_atomic(full, [](std::ostream& o) { o << "no room"; });
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(full.string() + ": write failed: No space left on device"), std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(fs::is_character_file(full));
}

TEST_F(AtomicFileTest, PipeIsWrittenIntoAndAPipeWithNoReaderFailsAtOnce) {
  const fs::path fifo = dir_ / "pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // No reader: opening it would block forever; it fails at once instead.
  EXPECT_THROW(write_file_atomic(fifo, [](std::ostream& o) { o << "x"; }), IoError);
  EXPECT_TRUE(fs::is_fifo(fifo));
  // With a reader the bytes arrive through it.
  const int reader = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
  ASSERT_GE(reader, 0);
  write_file_atomic(fifo, [](std::ostream& o) { o << "through"; });
  char buffer[16] = {};
  EXPECT_EQ(::read(reader, buffer, sizeof buffer), 7);
  EXPECT_EQ(std::string(buffer), "through");
  ::close(reader);
  EXPECT_TRUE(fs::is_fifo(fifo));
}

TEST_F(AtomicFileTest, SymlinkStaysALinkAndItsTargetIsReplaced) {
  const fs::path target = dir_ / "target.txt", link = dir_ / "link.txt";
  write_file_atomic(target, [](std::ostream& o) { o << "old"; });
  fs::create_symlink(target, link);
  write_file_atomic(link, [](std::ostream& o) { o << "new"; });
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(read(target), "new");
  EXPECT_EQ(entries(), 2u);
}

TEST_F(AtomicFileTest, PathsTheSystemCannotTakeSayWhy) {
  const auto message = [](const fs::path& p) {
    try {
      write_file_atomic(p, [](std::ostream& o) { o << "x"; });
    } catch (const IoError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(dir_ / std::string(256, 'n')).find("a name in the path is longer than 255 bytes (256)"),
            std::string::npos);
  // A 255-byte name is allowed: its temporary's name is shortened to fit.
  const fs::path longest = dir_ / std::string(255, 'm');
  write_file_atomic(longest, [](std::ostream& o) { o << "ok"; });
  EXPECT_EQ(read(longest), "ok");
  std::string deep = dir_.string();
  while (deep.size() < 4200) deep += "/d";
  EXPECT_NE(message(deep).find("the path is longer than 4095 bytes"), std::string::npos);
  fs::create_symlink(dir_ / "b", dir_ / "a");
  fs::create_symlink(dir_ / "a", dir_ / "b");
  EXPECT_NE(message(dir_ / "a").find("symbolic-link loop"), std::string::npos);
  EXPECT_NE(message(dir_).find("is a folder, not a file"), std::string::npos);
  EXPECT_NE(message(dir_ / "no" / "x").find("does not exist"), std::string::npos);
  EXPECT_NE(message("").find("an empty output file name"), std::string::npos);
}

TEST(FileRead, ReasonsAndBytes) {
  const fs::path dir = fs::temp_directory_path() / ("aimpath_file_read_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto message = [](const fs::path& p) {
    try {
      read_file_bytes(p);
    } catch (const IoError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(dir / "missing").find("missing: no such file"), std::string::npos);
  EXPECT_NE(message(dir).find("is a folder, not a file"), std::string::npos);
  EXPECT_NE(message(dir / std::string(300, 'n')).find("longer than 255 bytes (300)"), std::string::npos);
  fs::create_symlink(dir / "b", dir / "a");
  fs::create_symlink(dir / "a", dir / "b");
  EXPECT_NE(message(dir / "a").find("symbolic-link loop"), std::string::npos);
  {
    std::ofstream(dir / "f", std::ios::binary) << "0123456789";
  }
  bool complete = false;
  EXPECT_EQ(read_file_bytes(dir / "f", 4, &complete), "0123");
  EXPECT_FALSE(complete);
  EXPECT_EQ(read_file_bytes(dir / "f", 10, &complete), "0123456789");
  EXPECT_TRUE(complete);
  // A stream that is not a regular file is read to its end too.
  EXPECT_EQ(read_file_bytes("/dev/null", SIZE_MAX, &complete), "");
  EXPECT_TRUE(complete);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace aimpath
