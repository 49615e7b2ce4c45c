#include "aimpath/core/atomic_file.hpp"

#include <atomic>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <system_error>
#include <vector>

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

// A temporary file next to its destination, removed again unless committed.
class StagedFile {
 public:
  StagedFile(std::filesystem::path path, const std::function<void(std::ostream&)>& write, bool binary)
      : path_(std::move(path)), tmp_(temporary_name(path_)) {
    std::ofstream out(tmp_, binary ? std::ios::binary | std::ios::trunc : std::ios::trunc);
    if (!out) throw IoError(path_.string() + ": cannot create file (folder missing or not writable)");
    try {
      write(out);
      out.flush();
      if (!out) throw IoError(path_.string() + ": write failed (disk full?)");
    } catch (...) {
      out.close();
      remove_temporary();
      throw;
    }
    armed_ = true;
  }
  StagedFile(const StagedFile&) = delete;
  StagedFile& operator=(const StagedFile&) = delete;
  ~StagedFile() {
    if (armed_) remove_temporary();
  }
  void commit() {
    std::error_code ec;
    std::filesystem::rename(tmp_, path_, ec);
    if (ec) throw IoError(path_.string() + ": cannot rename temporary file into place: " + ec.message());
    armed_ = false;
  }

 private:
  void remove_temporary() const {
    std::error_code ignored;
    std::filesystem::remove(tmp_, ignored);
  }
  std::filesystem::path path_, tmp_;
  bool armed_ = false;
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
  for (auto& file : staged) file->commit();
}

}  // namespace aimpath
