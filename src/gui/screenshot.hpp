// The window as a PNG file (glReadPixels, stb_image_write), written atomically.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

namespace aimpath::gui {

/// PNG bytes of an RGB picture (row-major from the top, 3 bytes per pixel).
std::vector<std::uint8_t> encode_png(const std::uint8_t* rgb, int width, int height);

/// Reads the current framebuffer's width × height pixels (call after drawing, before the
/// buffers are swapped) and writes them to path as PNG (write_file_atomic). Throws IoError.
void write_screenshot(const std::filesystem::path& path, int width, int height);

}  // namespace aimpath::gui
