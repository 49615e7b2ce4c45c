#include "screenshot.hpp"

#define GL_GLEXT_PROTOTYPES
#include <GL/gl.h>
#include <stb_image_write.h>

#include <algorithm>
#include <ostream>

#include "aimpath/core/atomic_file.hpp"
#include "aimpath/core/error.hpp"

namespace aimpath::gui {

std::vector<std::uint8_t> encode_png(const std::uint8_t* rgb, int width, int height) {
  std::vector<std::uint8_t> png;
  auto append = [](void* context, void* data, int size) {
    auto* out = static_cast<std::vector<std::uint8_t>*>(context);
    const auto* bytes = static_cast<const std::uint8_t*>(data);
    out->insert(out->end(), bytes, bytes + size);
  };
  if (!stbi_write_png_to_func(append, &png, width, height, 3, rgb, 3 * width))
    throw ProcessingError("console: PNG encoding failed");
  return png;
}

void write_screenshot(const std::filesystem::path& path, int width, int height) {
  std::vector<std::uint8_t> pixels(static_cast<std::size_t>(3) * width * height);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, pixels.data());
  std::vector<std::uint8_t> flipped(pixels.size());  // GL's rows start at the bottom
  const std::size_t row = static_cast<std::size_t>(3) * width;
  for (int r = 0; r < height; ++r)
    std::copy_n(&pixels[(height - 1 - r) * row], row, &flipped[r * row]);
  const std::vector<std::uint8_t> png = encode_png(flipped.data(), width, height);
  write_file_atomic(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  });
}

}  // namespace aimpath::gui
