#pragma once
// The orbit camera: it circles a target point; world frame x east, y north, z up [m].
#include <Eigen/Core>

namespace rainflood::viewer {

struct OrbitCamera {
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double distance = 100;       ///< [m] from the target
  double azimuth_deg = -60;    ///< from east, counter-clockwise, of the camera seen from the target
  double elevation_deg = 35;   ///< above the horizon
  double fov_deg = 45;         ///< vertical field of view; 0 = orthographic, straight down, `distance` = half height

  [[nodiscard]] Eigen::Vector3d eye() const;
  [[nodiscard]] Eigen::Matrix4f view_projection(double aspect) const;
  /// Turns and zooms by input: degrees, and a factor on the distance.
  void orbit(double d_azimuth_deg, double d_elevation_deg, double zoom = 1.0);
};

}  // namespace rainflood::viewer
