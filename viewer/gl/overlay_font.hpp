#pragma once
// The overlay's text (FPS and time per stage): a built-in 5 x 7 pixel font rasterised on the CPU into
// an RGBA image that the renderer draws in a corner. Lower case prints as upper case; characters
// outside the font print as blanks.
#include <cstdint>
#include <string>
#include <vector>

namespace rainflood::viewer {

struct TextImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;  ///< row 0 at the top; white text on a translucent black box
};

/// Lines separated by '\n', each glyph scale x scale pixels per font pixel.
TextImage render_text(const std::string& text, int scale = 2);

}  // namespace rainflood::viewer
