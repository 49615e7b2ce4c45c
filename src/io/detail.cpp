#include "detail.hpp"


#include "aimpath/core/error.hpp"
#include "aimpath/core/file_read.hpp"
#include "aimpath/core/quote.hpp"

namespace aimpath::io::detail {

FileBuffer read_file(const std::filesystem::path& path, std::size_t max_bytes) {
  FileBuffer file;
  file.name = shown_path(path);
  file.bytes = read_file_bytes(path, max_bytes, &file.complete);
  return file;
}

void fail(const FileBuffer& file, const std::string& place, const std::string& what) {
  throw InputError(file.name + ": " + (place.empty() ? "" : place + ": ") + what);
}

std::string shown(std::string_view token) { return quote(token, 40); }

}  // namespace aimpath::io::detail
