#pragma once
// The environment map (DESIGN.md §5): an equirectangular image of the light around the scene, linear
// RGB, longitude across (east at u = 0.5, increasing counter-clockwise seen from above), the zenith on
// row 0. It lights the water by reflection and refraction and the rain through its 16 SH coefficients.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "viewer/shading/spherical_harmonics.hpp"

namespace rainflood::viewer {

struct EnvironmentMap {
  int width = 0;
  int height = 0;
  std::vector<float> rgb;  ///< width x height x 3, linear, row 0 = zenith

  /// Bilinear sample in direction d (unit; x east, y north, z up).
  [[nodiscard]] Eigen::Vector3d sample(const Eigen::Vector3d& d) const;
};

/// Where the terrain's sun light comes from (unit after normalising; x east, y north, z up): azimuth
/// 315 degrees in the hillshade convention (from the north-west), altitude 45 degrees.
inline const Eigen::Vector3d k_sun_direction{-0.5, 0.5, 0.70710678};

/// The built-in rainy sky: pale grey at the horizon, grey-blue at the zenith, brighter towards the sun
/// behind the clouds (k_sun_direction); below the horizon distant land, hazy at the horizon.
EnvironmentMap default_environment(int width = 256, int height = 128);

/// One colour in every direction (tests; a uniformly lit scene).
EnvironmentMap uniform_environment(const Eigen::Vector3d& rgb, int width = 32, int height = 16);

/// Reads an 8- or 16-bit PNG (grey, RGB or RGBA; sRGB, converted to linear) as an equirectangular
/// map. Throws rainflood::Error naming the file and what was expected.
EnvironmentMap read_environment_png(const std::string& path);

/// The map's projection on the 16 harmonics, one column per colour channel.
ShColour project_environment(const EnvironmentMap& map);

}  // namespace rainflood::viewer
