#include "viewer/gl/camera.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace rainflood::viewer {

namespace {
constexpr double k_deg = std::numbers::pi / 180;
}

Eigen::Vector3d OrbitCamera::eye() const {
  if (fov_deg <= 0) return target + Eigen::Vector3d(0, 0, 10 * distance + 1000);
  const double a = azimuth_deg * k_deg, e = elevation_deg * k_deg;
  return target + distance * Eigen::Vector3d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
}

Eigen::Matrix4d look_along(const Eigen::Vector3d& eye, const Eigen::Vector3d& forward) {
  const Eigen::Vector3d f = forward.normalized();
  const Eigen::Vector3d up_hint = std::abs(f.z()) > 0.999 ? Eigen::Vector3d(0, 1, 0) : Eigen::Vector3d(0, 0, 1);
  const Eigen::Vector3d s = f.cross(up_hint).normalized();
  const Eigen::Vector3d u = s.cross(f);
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();
  view.block<1, 3>(0, 0) = s.transpose();
  view.block<1, 3>(1, 0) = u.transpose();
  view.block<1, 3>(2, 0) = -f.transpose();
  view(0, 3) = -s.dot(eye);
  view(1, 3) = -u.dot(eye);
  view(2, 3) = f.dot(eye);
  return view;
}

double OrbitCamera::view_pitch_deg() const {
  const double horizon_pitch = std::atan(0.76 * std::tan(0.5 * fov_deg * k_deg)) / k_deg;
  return std::min(elevation_deg, std::max(horizon_pitch, elevation_deg - 10.0));
}

Eigen::Matrix4f OrbitCamera::view_projection(double aspect) const {
  const Eigen::Vector3d e = eye();
  Eigen::Vector3d f = (target - e).normalized();
  if (fov_deg > 0) {  // the same azimuth, tilted up to view_pitch_deg()
    const double a = azimuth_deg * k_deg, p = view_pitch_deg() * k_deg;
    f = -Eigen::Vector3d(std::cos(p) * std::cos(a), std::cos(p) * std::sin(a), std::sin(p));
  }
  const Eigen::Matrix4d view = look_along(e, f);
  Eigen::Matrix4d proj = Eigen::Matrix4d::Zero();
  const double far = (fov_deg <= 0 ? 20 * distance + 2000 : 10 * distance + 1000), near = fov_deg <= 0 ? 1.0 : std::max(0.05, distance * 1e-3);
  if (fov_deg <= 0) {
    const double h = distance, w = distance * aspect;
    proj(0, 0) = 1 / w;
    proj(1, 1) = 1 / h;
    proj(2, 2) = -2 / (far - near);
    proj(2, 3) = -(far + near) / (far - near);
    proj(3, 3) = 1;
  } else {
    const double t = 1 / std::tan(0.5 * fov_deg * k_deg);
    proj(0, 0) = t / aspect;
    proj(1, 1) = t;
    proj(2, 2) = -(far + near) / (far - near);
    proj(2, 3) = -2 * far * near / (far - near);
    proj(3, 2) = -1;
  }
  return (proj * view).cast<float>();
}

void OrbitCamera::orbit(double d_azimuth_deg, double d_elevation_deg, double zoom) {
  azimuth_deg = std::fmod(azimuth_deg + d_azimuth_deg, 360.0);
  elevation_deg = std::clamp(elevation_deg + d_elevation_deg, 2.0, 89.0);
  distance = std::clamp(distance * zoom, 1.0, 1e6);
}

}  // namespace rainflood::viewer
