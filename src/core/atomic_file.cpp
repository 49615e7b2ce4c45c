#include "aimpath/core/atomic_file.hpp"

#include <atomic>
#include <cerrno>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "aimpath/core/error.hpp"
#include "aimpath/core/file_read.hpp"
#include "aimpath/core/quote.hpp"

namespace aimpath {
namespace {

namespace fs = std::filesystem;

// A hidden temporary next to destination whose name stays within the system's limit.
fs::path temporary_name(const fs::path& destination) {
  static std::atomic<unsigned> counter{0};
  std::random_device rd;
  const std::string suffix = ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++) + "." +
                             std::to_string(rd() % 100000);
  std::string stem = destination.filename().native();
  const std::size_t room = kMaxFileNameBytes - 1 - suffix.size();
  if (stem.size() > room) stem.resize(room);
  return destination.parent_path() / ("." + stem + suffix);
}

// Where the bytes for path go: path itself, or the file a symbolic link at path names (the
// link stays a link). Throws IoError for a name the system cannot take, a link loop or a
// folder.
struct Destination {
  fs::path path;
  bool special = false;  // an existing file that is not a regular file (a device, a pipe)
};

Destination resolve(const fs::path& path) {
  const std::string name = shown_path(path);
  if (path.empty()) throw IoError("an empty output file name");
  if (path.filename().empty() || path.filename() == "." || path.filename() == "..")
    throw IoError(name + ": is a folder, not a file");
  if (path.native().size() > kMaxPathBytes) throw IoError(name + ": " + path_problem(path, ENAMETOOLONG));
  for (const auto& part : path)
    if (part.native().size() > kMaxFileNameBytes) throw IoError(name + ": " + path_problem(path, ENAMETOOLONG));
  Destination out{path, false};
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    const int err = errno;
    if (err == ENOENT) {
      struct stat lst {};
      if (::lstat(path.c_str(), &lst) == 0 && S_ISLNK(lst.st_mode))
        throw IoError(name + ": a symbolic link to a file that does not exist");
      return out;  // a new file; a missing folder is reported when the file is created
    }
    if (err == ENOTDIR || err == EACCES) return out;  // reported when the file is created
    throw IoError(name + ": " + path_problem(path, err));
  }
  if (S_ISDIR(st.st_mode)) throw IoError(name + ": is a folder, not a file");
  std::error_code ec;
  if (fs::is_symlink(fs::symlink_status(path, ec))) {
    out.path = fs::canonical(path, ec);
    if (ec) throw IoError(name + ": cannot resolve the symbolic link: " + ec.message());
  }
  out.special = !S_ISREG(st.st_mode);
  return out;
}

// Why a file cannot be created at path: the folder is missing, not a folder, not writable.
std::string creation_problem(const fs::path& path) {
  const fs::path folder = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  struct stat st {};
  if (::stat(folder.c_str(), &st) != 0)
    return errno == ENOENT ? "cannot create file: the folder '" + shown_path(folder) + "' does not exist"
                           : "cannot create file: " + path_problem(folder, errno);
  if (!S_ISDIR(st.st_mode)) return "cannot create file: '" + shown_path(folder) + "' is not a folder";
  if (::access(folder.c_str(), W_OK) != 0)
    return "cannot create file: the folder '" + shown_path(folder) + "' is not writable";
  return "cannot create file";
}

// Writes all of bytes to fd; returns 0 or the errno of the failure.
int write_all_fd(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return 0;
}

// One output, staged: a regular file goes to a temporary next to it and is renamed into
// place on commit; an existing device or pipe is never replaced: its bytes are held in
// memory and written into it as it is on commit (nothing to rename, nothing to undo).
class StagedFile {
 public:
  StagedFile(const fs::path& path, const std::function<void(std::ostream&)>& write, bool binary)
      : name_(shown_path(path)) {
    const Destination destination = resolve(path);
    path_ = destination.path;
    if (destination.special) {
      special_ = true;
      std::ostringstream buffer(binary ? std::ios::out | std::ios::binary : std::ios::out);
      write(buffer);
      held_ = std::move(buffer).str();
      return;
    }
    tmp_ = temporary_name(path_);
    std::ofstream out(tmp_, binary ? std::ios::binary | std::ios::trunc : std::ios::trunc);
    if (!out) throw IoError(name_ + ": " + creation_problem(path_));
    armed_ = true;
    try {
      write(out);
      out.flush();
      if (!out) throw IoError(name_ + ": write failed (disk full?)");
    } catch (...) {
      out.close();
      remove_temporary();
      armed_ = false;
      throw;
    }
  }
  StagedFile(const StagedFile&) = delete;
  StagedFile& operator=(const StagedFile&) = delete;
  ~StagedFile() {
    if (armed_) remove_temporary();
  }
  void commit() {
    if (special_) {
      const int fd = ::open(path_.c_str(), O_WRONLY | O_CLOEXEC | O_NONBLOCK);
      if (fd < 0) throw IoError(name_ + ": cannot open for writing: " + path_problem(path_, errno));
      // Blocking writes from here on: a pipe's reader is given the time it takes.
      ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
      const int err = write_all_fd(fd, held_);
      const int close_err = ::close(fd) == 0 ? 0 : errno;
      if (err != 0 || close_err != 0) throw IoError(name_ + ": write failed: " + path_problem(path_, err ? err : close_err));
      return;
    }
    std::error_code ec;
    fs::rename(tmp_, path_, ec);
    if (ec) throw IoError(name_ + ": cannot rename temporary file into place: " + ec.message());
    armed_ = false;
  }
  bool special() const { return special_; }

 private:
  void remove_temporary() const {
    std::error_code ignored;
    fs::remove(tmp_, ignored);
  }
  std::string name_;
  fs::path path_, tmp_;
  bool armed_ = false;
  bool special_ = false;
  std::string held_;
};

}  // namespace

void write_file_atomic(const std::filesystem::path& path,
                       const std::function<void(std::ostream&)>& write, bool binary) {
  StagedFile(path, write, binary).commit();
}

void write_files_atomic(std::span<const AtomicOutput> outputs) {
  std::vector<std::unique_ptr<StagedFile>> staged;
  staged.reserve(outputs.size());
  for (const AtomicOutput& output : outputs)
    staged.push_back(std::make_unique<StagedFile>(output.path, output.write, output.binary));
  // Renames first (they rarely fail), then devices and pipes, which cannot be undone.
  for (auto& file : staged)
    if (!file->special()) file->commit();
  for (auto& file : staged)
    if (file->special()) file->commit();
}

}  // namespace aimpath
