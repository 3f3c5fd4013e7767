#include "viewer/gl/png_writer.hpp"

#include <png.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "core/error.hpp"

namespace rainflood::viewer {

void flip_rows(std::vector<std::uint8_t>& rgba, int width, int height) {
  const std::size_t row = static_cast<std::size_t>(width) * 4;
  for (int y = 0; y < height / 2; ++y)
    std::swap_ranges(rgba.begin() + static_cast<std::ptrdiff_t>(y * row), rgba.begin() + static_cast<std::ptrdiff_t>((y + 1) * row),
                     rgba.begin() + static_cast<std::ptrdiff_t>((height - 1 - y) * row));
}

void write_png(const std::string& path, const std::vector<std::uint8_t>& rgba, int width, int height) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(width);
  image.height = static_cast<png_uint_32>(height);
  image.format = PNG_FORMAT_RGBA;
  const std::string tmp = path + ".part";
  if (!png_image_write_to_file(&image, tmp.c_str(), 0, rgba.data(), 0, nullptr)) {
    std::remove(tmp.c_str());
    throw Error("frame " + path + ": " + image.message + "; expected a writable folder");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw Error("frame " + path + ": " + ec.message());
}

}  // namespace rainflood::viewer
