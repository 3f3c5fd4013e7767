#include "viewer/shading/sprites.hpp"

#include <algorithm>
#include <cmath>

namespace rainflood::viewer {

float drop_matte(float across, float along) {
  const float sigma = 0.35f;
  const float a = std::exp(-0.5f * across * across / (sigma * sigma));
  const float ends = std::clamp(std::min(along, 1.0f - along) / 0.2f, 0.0f, 1.0f);
  return a * ends * ends * (3.0f - 2.0f * ends);
}

std::vector<std::uint8_t> drop_matte_texture(int size) {
  std::vector<std::uint8_t> t(static_cast<std::size_t>(size) * size);
  for (int v = 0; v < size; ++v)
    for (int u = 0; u < size; ++u) {
      const float across = 2.0f * (static_cast<float>(u) + 0.5f) / static_cast<float>(size) - 1.0f;
      const float along = (static_cast<float>(v) + 0.5f) / static_cast<float>(size);
      t[static_cast<std::size_t>(v) * size + u] = static_cast<std::uint8_t>(std::lround(255.0f * drop_matte(across, along)));
    }
  return t;
}

int splash_category(double slope_deg) { return slope_deg < 10 ? 0 : (slope_deg < 30 ? 1 : 2); }

std::vector<std::uint8_t> splash_textures(int size) {
  std::vector<std::uint8_t> t(static_cast<std::size_t>(k_splash_categories) * k_splash_frames * size * size * 4, 0);
  for (int cat = 0; cat < k_splash_categories; ++cat)
    for (int f = 0; f < k_splash_frames; ++f) {
      const float age = (static_cast<float>(f) + 0.5f) / k_splash_frames;  // 0..1 over the splash
      const float radius = 0.15f + 0.7f * std::sqrt(age);                   // the crown widens
      const float height = 0.9f * std::sin(3.14159f * std::min(1.0f, age * 1.3f));  // rises, then falls
      const float fade = 1.0f - age * age;
      const float skew = cat == 0 ? 0.0f : (cat == 1 ? 0.35f : 0.8f);      // thrown downhill (+u)
      std::uint8_t* layer = t.data() + static_cast<std::size_t>(cat * k_splash_frames + f) * size * size * 4;
      for (int v = 0; v < size; ++v)
        for (int u = 0; u < size; ++u) {
          const float x = 2.0f * (static_cast<float>(u) + 0.5f) / static_cast<float>(size) - 1.0f;  // -1..1
          const float y = (static_cast<float>(v) + 0.5f) / static_cast<float>(size);               // 0 = surface
          // The sheet: a band around |x - skew y| = radius, up to the crown's height, thicker at the base.
          const float xs = x - skew * y;
          const float wall = std::exp(-std::pow((std::abs(xs) - radius * (1.0f + 0.3f * y)) / (0.06f + 0.05f * (1 - y)), 2.0f));
          const float top = std::clamp((height - y) / 0.1f, 0.0f, 1.0f);
          // Droplets thrown off the crown's rim.
          const float rim = std::exp(-std::pow((std::abs(xs) - radius * 1.2f) / 0.05f, 2.0f) - std::pow((y - height) / 0.05f, 2.0f));
          float a = (wall * top + rim) * fade;
          if (cat == 2) a *= 0.5f + 0.5f * std::exp(-y * 2.0f);
          const auto alpha = static_cast<std::uint8_t>(std::lround(255.0f * std::clamp(a, 0.0f, 1.0f)));
          std::uint8_t* p = layer + (static_cast<std::size_t>(v) * size + u) * 4;
          p[0] = p[1] = p[2] = 255;
          p[3] = alpha;
        }
    }
  return t;
}

}  // namespace rainflood::viewer
