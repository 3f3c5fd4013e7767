#include "viewer/shading/spherical_harmonics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace rainflood::viewer {

namespace {

constexpr double k_pi = std::numbers::pi;

/// Gauss-Legendre nodes and weights on [-1, 1] (Newton on P_n from the Chebyshev guesses).
void gauss_legendre(int n, std::vector<double>& x, std::vector<double>& w) {
  x.assign(static_cast<std::size_t>(n), 0.0);
  w.assign(static_cast<std::size_t>(n), 0.0);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(k_pi * (i + 0.75) / (n + 0.5));
    double dp = 1;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1) * z * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      const double pn = n == 0 ? 1 : (n == 1 ? z : p1);
      const double pn1 = n == 1 ? 1 : p0;
      dp = n * (z * pn - pn1) / (z * z - 1);
      const double step = pn / dp;
      z -= step;
      if (std::abs(step) < 1e-15) break;
    }
    x[static_cast<std::size_t>(i)] = z;
    w[static_cast<std::size_t>(i)] = 2 / ((1 - z * z) * dp * dp);
  }
}

}  // namespace

ShVector sh_basis(const Eigen::Vector3d& d) {
  const double x = d.x(), y = d.y(), z = d.z();
  const double s = 1.0 / std::sqrt(k_pi);
  ShVector c;
  c(0) = 0.5 * s;
  c(1) = std::sqrt(3.0) / 2 * s * y;
  c(2) = std::sqrt(3.0) / 2 * s * z;
  c(3) = std::sqrt(3.0) / 2 * s * x;
  c(4) = std::sqrt(15.0) / 2 * s * x * y;
  c(5) = std::sqrt(15.0) / 2 * s * y * z;
  c(6) = std::sqrt(5.0) / 4 * s * (3 * z * z - 1);
  c(7) = std::sqrt(15.0) / 2 * s * x * z;
  c(8) = std::sqrt(15.0) / 4 * s * (x * x - y * y);
  c(9) = std::sqrt(35.0 / 2) / 4 * s * y * (3 * x * x - y * y);
  c(10) = std::sqrt(105.0) / 2 * s * x * y * z;
  c(11) = std::sqrt(21.0 / 2) / 4 * s * y * (5 * z * z - 1);
  c(12) = std::sqrt(7.0) / 4 * s * z * (5 * z * z - 3);
  c(13) = std::sqrt(21.0 / 2) / 4 * s * x * (5 * z * z - 1);
  c(14) = std::sqrt(105.0) / 4 * s * z * (x * x - y * y);
  c(15) = std::sqrt(35.0 / 2) / 4 * s * x * (x * x - 3 * y * y);
  return c;
}

ShVector sh_project(const std::function<double(const Eigen::Vector3d&)>& f, int n_theta, int n_phi) {
  std::vector<double> mu, w;
  gauss_legendre(n_theta, mu, w);
  ShVector c = ShVector::Zero();
  const double dphi = 2 * k_pi / n_phi;
  for (int i = 0; i < n_theta; ++i) {
    const double z = mu[static_cast<std::size_t>(i)];
    const double r = std::sqrt(std::max(0.0, 1 - z * z));
    for (int j = 0; j < n_phi; ++j) {
      const double phi = (j + 0.5) * dphi;
      const Eigen::Vector3d d(r * std::cos(phi), r * std::sin(phi), z);
      c += (w[static_cast<std::size_t>(i)] * dphi * f(d)) * sh_basis(d);
    }
  }
  return c;
}

double sh_reconstruct(const ShVector& c, const Eigen::Vector3d& d) { return c.dot(sh_basis(d)); }

ZonalVector sh_zonal_project(const std::function<double(double)>& f_of_theta, int n) {
  std::vector<double> mu, w;
  gauss_legendre(n, mu, w);
  ZonalVector zl = ZonalVector::Zero();
  for (int i = 0; i < n; ++i) {
    const double z = mu[static_cast<std::size_t>(i)];
    const double f = f_of_theta(std::acos(std::clamp(z, -1.0, 1.0)));
    const ShVector y = sh_basis(Eigen::Vector3d(std::sqrt(std::max(0.0, 1 - z * z)), 0, z));
    for (int l = 0; l < k_sh_bands; ++l) zl(l) += 2 * k_pi * w[static_cast<std::size_t>(i)] * f * y(l * (l + 1));
  }
  return zl;
}

ShVector sh_rotate_zonal(const ZonalVector& zonal, const Eigen::Vector3d& axis) {
  const ShVector y = sh_basis(axis.normalized());
  ShVector c;
  for (int l = 0; l < k_sh_bands; ++l)
    for (int m = -l; m <= l; ++m) c(l * (l + 1) + m) = std::sqrt(4 * k_pi / (2 * l + 1)) * zonal(l) * y(l * (l + 1) + m);
  return c;
}

}  // namespace rainflood::viewer
