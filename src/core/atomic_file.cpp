#include "aimpath/core/atomic_file.hpp"

#include <atomic>
#include <fstream>
#include <random>
#include <string>
#include <system_error>

#include <unistd.h>

#include "aimpath/core/error.hpp"

namespace aimpath {
namespace {

std::filesystem::path temporary_name(const std::filesystem::path& path) {
  static std::atomic<unsigned> counter{0};
  std::random_device rd;
  const std::string suffix = ".tmp." + std::to_string(::getpid()) + "." +
                             std::to_string(counter++) + "." + std::to_string(rd() % 100000);
  std::filesystem::path tmp = path;
  tmp += suffix;
  return tmp;
}

}  // namespace

void write_file_atomic(const std::filesystem::path& path,
                       const std::function<void(std::ostream&)>& write, bool binary) {
  const std::filesystem::path tmp = temporary_name(path);
  struct Remover {
    const std::filesystem::path& p;
    bool armed = true;
    ~Remover() {
      if (armed) {
        std::error_code ec;
        std::filesystem::remove(p, ec);
      }
    }
  } remover{tmp};

  {
    std::ofstream out(tmp, binary ? std::ios::binary | std::ios::trunc : std::ios::trunc);
    if (!out) throw IoError(path.string() + ": cannot create file (folder missing or not writable)");
    write(out);
    out.flush();
    if (!out) throw IoError(path.string() + ": write failed (disk full?)");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw IoError(path.string() + ": cannot rename temporary file into place: " + ec.message());
  remover.armed = false;
}

}  // namespace aimpath
