#pragma once
// Real spherical harmonics of the 4 lowest bands (16 functions), the basis of the PRT rain lighting
// (paper II-D, eqs. 17-20; DESIGN.md §5). Directions are unit vectors in the world frame: x east,
// y north, z up; theta is the polar angle from +z. Index k = l (l + 1) + m, l = 0..3, m = -l..l.
#include <Eigen/Core>
#include <functional>

namespace rainflood::viewer {

constexpr int k_sh_bands = 4;
constexpr int k_sh_count = k_sh_bands * k_sh_bands;

using ShVector = Eigen::Matrix<double, k_sh_count, 1>;  ///< coefficients of one scalar function
using ShColour = Eigen::Matrix<double, k_sh_count, 3>;  ///< coefficients of an RGB function (one column each)
using ZonalVector = Eigen::Vector4d;                     ///< z_l of a function symmetric about an axis

/// The 16 orthonormal real harmonics y_lm at unit direction d.
ShVector sh_basis(const Eigen::Vector3d& d);

/// f_lm = integral over the sphere of f y_lm, by Gauss-Legendre quadrature in cos(theta) (n_theta
/// nodes) times the midpoint rule in phi (n_phi nodes): exact for band-limited f of degree < 2 n_theta.
ShVector sh_project(const std::function<double(const Eigen::Vector3d&)>& f, int n_theta = 48, int n_phi = 96);

/// sum_lm c_lm y_lm(d): the band-limited reconstruction (paper eq. 20).
double sh_reconstruct(const ShVector& c, const Eigen::Vector3d& d);

/// z_l = 2 pi integral_0^pi f(theta) y_l0(theta) sin(theta) dtheta, for f symmetric about +z,
/// by Gauss-Legendre quadrature with n nodes.
ZonalVector sh_zonal_project(const std::function<double(double)>& f_of_theta, int n = 256);

/// The coefficients of that zonal function turned so that its axis is `axis`:
/// c_lm = sqrt(4 pi / (2 l + 1)) z_l y_lm(axis).
ShVector sh_rotate_zonal(const ZonalVector& zonal, const Eigen::Vector3d& axis);

}  // namespace rainflood::viewer
