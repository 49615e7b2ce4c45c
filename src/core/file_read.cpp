#include "aimpath/core/file_read.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "aimpath/core/error.hpp"
#include "aimpath/core/quote.hpp"

namespace aimpath {
namespace {

// Closes a file descriptor on every way out.
struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

std::string path_problem(const std::filesystem::path& path, int err) {
  switch (err) {
    case ENOENT: return "no such file";
    case ENAMETOOLONG: {
      for (const auto& part : path)
        if (part.native().size() > kMaxFileNameBytes)
          return "a name in the path is longer than " + std::to_string(kMaxFileNameBytes) + " bytes (" +
                 std::to_string(part.native().size()) + ")";
      return "the path is longer than " + std::to_string(kMaxPathBytes) + " bytes (" +
             std::to_string(path.native().size()) + ")";
    }
    case ELOOP: return "too many levels of symbolic links (a symbolic-link loop?)";
    case EACCES: return "permission denied";
    case ENOTDIR: return "a part of the path is not a folder";
    case EISDIR: return "is a folder, not a file";
    case ENXIO: return "a pipe with no reader or a device that is not there";
    default: return std::strerror(err);
  }
}

std::string shown_path(const std::filesystem::path& path) {
  std::string text = printable(path.native());
  if (text.size() <= 200) return text;
  const auto continuation = [&](std::size_t i) { return (static_cast<unsigned char>(text[i]) & 0xC0u) == 0x80u; };
  std::size_t head = 60, tail = text.size() - 120;
  while (head > 0 && continuation(head)) --head;
  while (tail < text.size() && continuation(tail)) ++tail;
  return text.substr(0, head) + "..." + text.substr(tail);
}

std::string read_file_bytes(const std::filesystem::path& path, std::size_t max_bytes, bool* complete) {
  const std::string name = shown_path(path);
  Fd file;
  file.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (file.fd < 0) throw IoError(name + ": " + path_problem(path, errno));
  struct stat st {};
  if (::fstat(file.fd, &st) != 0) throw IoError(name + ": " + path_problem(path, errno));
  if (S_ISDIR(st.st_mode)) throw IoError(name + ": is a folder, not a file");
  const bool regular = S_ISREG(st.st_mode);
  std::string bytes;
  std::size_t limit = max_bytes;
  if (regular) {
    const auto size = static_cast<std::uint64_t>(st.st_size);
    if (size < limit) limit = static_cast<std::size_t>(size);
    bytes.reserve(limit);
  }
  char chunk[1 << 16];
  bool more = true;
  while (bytes.size() < limit) {
    const std::size_t want = std::min(sizeof chunk, limit - bytes.size());
    const ssize_t got = ::read(file.fd, chunk, want);
    if (got < 0) {
      if (errno == EINTR) continue;
      throw IoError(name + ": read failed after " + std::to_string(bytes.size()) + " bytes: " +
                    path_problem(path, errno));
    }
    if (got == 0) {
      more = false;
      break;
    }
    if (!regular && bytes.size() + static_cast<std::size_t>(got) > kMaxStreamBytes)
      throw IoError(name + ": not a regular file and longer than " + std::to_string(kMaxStreamBytes) +
                    " bytes");
    bytes.append(chunk, static_cast<std::size_t>(got));
  }
  if (more && bytes.size() >= limit) {
    // At the limit: the file is complete if nothing follows.
    char probe = 0;
    ssize_t got = 0;
    do got = ::read(file.fd, &probe, 1);
    while (got < 0 && errno == EINTR);
    more = got > 0;
  }
  if (complete) *complete = !more;
  return bytes;
}

}  // namespace aimpath
