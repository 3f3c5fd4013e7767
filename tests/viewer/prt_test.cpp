// The PRT engine of the rain lighting (DESIGN.md §5): the spherical harmonics against numerical
// integration, and the drop's radiance transfer function against its energy bound and against an
// independent Monte Carlo ray trace through a sphere.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "viewer/shading/drop_transfer.hpp"
#include "viewer/shading/environment.hpp"
#include "viewer/shading/spherical_harmonics.hpp"

using namespace rainflood::viewer;
using Eigen::Vector3d;

namespace {
constexpr double k_pi = std::numbers::pi;

/// Plain midpoint rule in (theta, phi) with sin(theta) weights: an integrator independent of the
/// Gauss-Legendre one that sh_project uses.
double integrate_sphere(const std::function<double(const Vector3d&)>& f, int nt = 400, int np = 800) {
  double s = 0;
  for (int i = 0; i < nt; ++i) {
    const double t = (i + 0.5) * k_pi / nt;
    for (int j = 0; j < np; ++j) {
      const double p = (j + 0.5) * 2 * k_pi / np;
      s += f(Vector3d(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t))) * std::sin(t);
    }
  }
  return s * (k_pi / nt) * (2 * k_pi / np);
}
}  // namespace

TEST(SphericalHarmonics, TheBasisIsOrthonormal) {
  for (int a = 0; a < k_sh_count; ++a)
    for (int b = a; b < k_sh_count; ++b) {
      const double dot = integrate_sphere([&](const Vector3d& d) { return sh_basis(d)(a) * sh_basis(d)(b); }, 200, 400);
      EXPECT_NEAR(dot, a == b ? 1.0 : 0.0, 2e-4) << "y" << a << " . y" << b;
    }
}

TEST(SphericalHarmonics, ProjectionMatchesNumericalIntegration) {
  // A smooth function that is not band-limited: its coefficients are the integrals f y_lm.
  auto f = [](const Vector3d& d) { return std::exp(0.7 * d.x() - 0.4 * d.z()) + d.y() * d.y() * d.z(); };
  const ShVector c = sh_project(f);
  for (int k = 0; k < k_sh_count; ++k) {
    const double ref = integrate_sphere([&](const Vector3d& d) { return f(d) * sh_basis(d)(k); });
    EXPECT_NEAR(c(k), ref, 1e-4) << "coefficient " << k;
  }
}

TEST(SphericalHarmonics, BandLimitedFunctionsReconstructExactly) {
  std::mt19937 gen(3);
  std::normal_distribution<double> g;
  ShVector c;
  for (int k = 0; k < k_sh_count; ++k) c(k) = g(gen);
  const ShVector back = sh_project([&](const Vector3d& d) { return sh_reconstruct(c, d); });
  EXPECT_LT((back - c).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(SphericalHarmonics, TheClampedCosineHasItsAnalyticZonalCoefficientsOnAnyAxis) {
  // z_l of max(0, cos theta): sqrt(pi)/2, sqrt(pi/3), sqrt(5 pi)/8, 0.
  const ZonalVector analytic(std::sqrt(k_pi) / 2, std::sqrt(k_pi / 3), std::sqrt(5 * k_pi) / 8, 0.0);
  const ZonalVector z = sh_zonal_project([](double t) { return std::max(0.0, std::cos(t)); }, 2048);
  EXPECT_LT((z - analytic).cwiseAbs().maxCoeff(), 1e-5);
  const Vector3d axis = Vector3d(0.3, -0.5, 0.8).normalized();
  const ShVector rotated = sh_rotate_zonal(analytic, axis);
  for (int k = 0; k < k_sh_count; ++k) {
    const double ref = integrate_sphere([&](const Vector3d& d) { return std::max(0.0, d.dot(axis)) * sh_basis(d)(k); });
    EXPECT_NEAR(rotated(k), ref, 2e-4) << "coefficient " << k;
  }
}

TEST(DropTransfer, FresnelHasItsKnownValues) {
  const double eta = 1.333;
  EXPECT_NEAR(fresnel_reflectance(1.0, eta), std::pow((eta - 1) / (eta + 1), 2), 1e-12);  // 2.04 %
  EXPECT_NEAR(fresnel_reflectance(0.0, eta), 1.0, 1e-12);                                // grazing
  EXPECT_NEAR(fresnel_reflectance(std::cos(std::atan(1 / eta)), 1 / eta), fresnel_reflectance(std::cos(std::atan(eta)), eta), 1e-12)
      << "reciprocity: inside at beta as outside at gamma";
}

TEST(DropTransfer, EnergyIsAtMostTheIncomingLight) {
  const DropTransfer rtf;
  EXPECT_LE(rtf.total_power(), 1.0);
  EXPECT_GT(rtf.total_power(), 0.995) << "paths beyond n = 9 carry 0.017 %";
  // The integral of the interpolated intensity over the sphere agrees with the binned power.
  const double integral = integrate_sphere([&](const Vector3d& d) { return rtf.intensity(std::acos(d.z())); }, 2000, 8);
  EXPECT_NEAR(integral, rtf.total_power(), 2e-3);
  EXPECT_NEAR(rtf.zonal()(0), rtf.total_power() / (2 * std::sqrt(k_pi)), 1e-4);
}

TEST(DropTransfer, ThePrimaryRainbowIsAt42DegreesFromTheAntisolarPoint) {
  const DropTransfer rtf;
  double best = 0, at = 0;
  for (double deg = 125; deg <= 150; deg += 0.1) {
    const double i = rtf.intensity(deg * k_pi / 180);
    if (i > best) best = i, at = deg;
  }
  EXPECT_NEAR(180 - at, 42.0, 1.0);
}

TEST(DropTransfer, MatchesAMonteCarloRayTraceThroughASphere) {
  // Rays along -z onto the unit sphere, uniform over its disc; at each surface a Russian roulette
  // between Fresnel reflection and refraction (vector Snell's law), until the ray leaves.
  const double eta = 1.333;
  const int rays = 4000000, bins = 36;
  std::vector<double> mc(bins, 0.0);
  std::mt19937_64 gen(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto refract = [](const Vector3d& d, const Vector3d& n, double ratio) {  // n against d, ratio = n1/n2
    const double c = -n.dot(d);
    const double k = 1 - ratio * ratio * (1 - c * c);
    return (ratio * d + (ratio * c - std::sqrt(std::max(0.0, k))) * n).normalized();
  };
  const Vector3d along(0, 0, -1);
  for (int r = 0; r < rays; ++r) {
    double x, y;
    do {
      x = 2 * u(gen) - 1;
      y = 2 * u(gen) - 1;
    } while (x * x + y * y >= 1);
    Vector3d p(x, y, std::sqrt(1 - x * x - y * y));
    Vector3d d = along;
    Vector3d out;
    if (u(gen) < fresnel_reflectance(-d.dot(p), eta)) {
      out = d - 2 * d.dot(p) * p;
    } else {
      d = refract(d, p, 1 / eta);
      for (int bounce = 0;; ++bounce) {
        p = p - 2 * p.dot(d) * d;  // the far side of the sphere
        const double cos_i = d.dot(p);
        if (bounce < 60 && u(gen) < fresnel_reflectance(cos_i, 1 / eta)) {
          d = d - 2 * cos_i * p;
          continue;
        }
        out = refract(d, -p, eta);
        break;
      }
    }
    const double theta = std::acos(std::clamp(out.dot(along), -1.0, 1.0));
    mc[std::min(bins - 1, static_cast<int>(theta / k_pi * bins))] += 1.0 / rays;
  }
  const DropTransfer rtf;
  const auto& fine = rtf.bin_power();
  const int per = static_cast<int>(fine.size()) / bins;
  double l1 = 0;
  for (int b = 0; b < bins; ++b) {
    double cf = 0;
    for (int k = 0; k < per; ++k) cf += fine[static_cast<std::size_t>(b * per + k)];
    l1 += std::abs(cf - mc[static_cast<std::size_t>(b)]);
  }
  EXPECT_LT(l1, 0.01) << "the closed form's distribution over 5-degree bins against the ray trace";
  // The zonal SH coefficients, the part the renderer uses, within 1 % of z_0.
  const ZonalVector zc = rtf.zonal();
  ZonalVector zm = ZonalVector::Zero();
  for (int b = 0; b < bins; ++b) {
    const double t = (b + 0.5) * k_pi / bins;
    const ShVector y = sh_basis(Vector3d(std::sin(t), 0, std::cos(t)));
    for (int l = 0; l < k_sh_bands; ++l) zm(l) += mc[static_cast<std::size_t>(b)] * y(l * (l + 1));
  }
  for (int l = 0; l < k_sh_bands; ++l) EXPECT_NEAR(zc(l), zm(l), 0.01 * zc(0)) << "band " << l;
}

TEST(Environment, AUniformMapProjectsOnTheConstantHarmonicAlone) {
  const ShColour c = project_environment(uniform_environment(Vector3d(0.2, 0.5, 0.9)));
  EXPECT_NEAR(c(0, 0), 0.2 * 2 * std::sqrt(k_pi), 1e-6);
  EXPECT_NEAR(c(0, 2), 0.9 * 2 * std::sqrt(k_pi), 1e-6);
  EXPECT_LT(c.bottomRows(k_sh_count - 1).cwiseAbs().maxCoeff(), 1e-6);
  // A drop in uniform light sends out the light times its total power, in every direction.
  const DropTransfer rtf;
  const ShVector t = sh_rotate_zonal(rtf.zonal(), Vector3d(0.2, 0.9, -0.3).normalized());
  EXPECT_NEAR(c.col(1).dot(t), 0.5 * rtf.total_power(), 1e-4);
}
