#include "aimpath/core/atomic_file.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "aimpath/core/error.hpp"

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

}  // namespace
}  // namespace aimpath
