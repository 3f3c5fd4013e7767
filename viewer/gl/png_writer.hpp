#pragma once
// PNG frames, written to a temporary name and renamed when complete.
#include <cstdint>
#include <string>
#include <vector>

namespace rainflood::viewer {

/// rgba: width x height x 4 bytes, row 0 at the top. Throws rainflood::Error naming the file.
/// Turns an RGBA image upside down in place (OpenGL reads row 0 at the bottom).
void flip_rows(std::vector<std::uint8_t>& rgba, int width, int height);

void write_png(const std::string& path, const std::vector<std::uint8_t>& rgba, int width, int height);

}  // namespace rainflood::viewer
