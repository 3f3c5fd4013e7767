#pragma once
// The orbit camera: it circles a target point; world frame x east, y north, z up [m].
#include <Eigen/Core>

namespace rainflood::viewer {

/// The view matrix of an eye [m] looking along `forward` (any length), z up (y up when looking
/// straight up or down).
Eigen::Matrix4d look_along(const Eigen::Vector3d& eye, const Eigen::Vector3d& forward);

struct OrbitCamera {
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double distance = 100;       ///< [m] from the target
  double azimuth_deg = -60;    ///< from east, counter-clockwise, of the camera seen from the target
  double elevation_deg = 20;   ///< above the horizon
  double fov_deg = 45;         ///< vertical field of view; 0 = orthographic, straight down, `distance` = half height

  [[nodiscard]] Eigen::Vector3d eye() const;
  /// The view's pitch below the horizontal [degrees]: the elevation, but at most the pitch that puts
  /// the horizon 12 % of the frame below its top edge (so the sky is in the frame), unless that would
  /// drop the target more than 10 degrees below the frame's centre.
  [[nodiscard]] double view_pitch_deg() const;
  [[nodiscard]] Eigen::Matrix4f view_projection(double aspect) const;
  /// Turns and zooms by input: degrees, and a factor on the distance.
  void orbit(double d_azimuth_deg, double d_elevation_deg, double zoom = 1.0);
};

}  // namespace rainflood::viewer
