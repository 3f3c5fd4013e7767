#pragma once
// Procedural textures of the rain and the splashes (documented in docs/viewer.md).
// - The drop's alpha matte: across the streak a Gaussian of the drop's width (sigma = 0.35 of the
//   half-width), along it a plateau with smooth ends (the drop's motion blur over the exposure).
// - Splashes: six frames of a crown (paper Fig. 4): a ring that rises, opens and fades, drawn as the
//   side view of the crown's sheet. Three sets by the angle between z and the surface normal:
//   flat (< 10 deg): a symmetric crown; sloping (10..30 deg): the crown thrown downhill, lopsided;
//   steep (> 30 deg): a smeared spray sheet.
#include <cstdint>
#include <vector>

namespace rainflood::viewer {

constexpr int k_splash_frames = 6;
constexpr int k_splash_categories = 3;

/// Alpha of the matte at (across, along), across in [-1, 1] over the streak's width and along in
/// [0, 1] over its length.
float drop_matte(float across, float along);

/// A size x size single-channel (alpha) matte texture, row 0 at along = 0.
std::vector<std::uint8_t> drop_matte_texture(int size);

/// 0, 1 or 2 by the angle [deg] between the z axis and the surface normal.
int splash_category(double slope_deg);

/// k_splash_categories x k_splash_frames layers of size x size RGBA (white, alpha carries the shape),
/// layer = category * k_splash_frames + frame; row 0 at the bottom (the surface).
std::vector<std::uint8_t> splash_textures(int size);

}  // namespace rainflood::viewer
