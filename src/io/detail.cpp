#include "detail.hpp"

#include <fstream>
#include <system_error>

#include "aimpath/core/error.hpp"

namespace aimpath::io::detail {

FileBuffer read_file(const std::filesystem::path& path, std::size_t max_bytes) {
  FileBuffer file;
  file.name = path.string();
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw IoError(file.name + ": no such file");
  if (std::filesystem::is_directory(status)) throw IoError(file.name + ": is a folder, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(file.name + ": cannot open for reading (permissions?)");
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw IoError(file.name + ": cannot read the file size: " + ec.message());
  const std::size_t n = size > max_bytes ? max_bytes : static_cast<std::size_t>(size);
  file.complete = n == size;
  file.bytes.resize(n);
  in.read(file.bytes.data(), static_cast<std::streamsize>(n));
  if (static_cast<std::size_t>(in.gcount()) != n)
    throw IoError(file.name + ": read failed after " + std::to_string(in.gcount()) + " of " +
                  std::to_string(n) + " bytes");
  return file;
}

void fail(const FileBuffer& file, const std::string& place, const std::string& what) {
  throw InputError(file.name + ": " + (place.empty() ? "" : place + ": ") + what);
}

std::string shown(std::string_view token) {
  constexpr std::size_t kMax = 40;
  std::string s(token.substr(0, kMax));
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
  return "'" + s + (token.size() > kMax ? "...'" : "'");
}

}  // namespace aimpath::io::detail
