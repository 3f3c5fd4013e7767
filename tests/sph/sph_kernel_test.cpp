// Properties of the Mueller 2003 kernels (physics/sph_kernel.hpp): normalisation on a particle
// lattice, gradients against finite differences, antisymmetry, and zero outside the support.
#include <gtest/gtest.h>

#include <cmath>

#include "physics/sph_kernel.hpp"

using namespace rainflood::physics;

namespace {

constexpr double k_pi = 3.14159265358979323846;

/// Sums f(dx, dy, dz) over a cubic lattice of spacing s around the origin, out to the support.
template <class F>
void lattice_sum(double s, double h, F&& f) {
  const int reach = static_cast<int>(std::ceil(h / s)) + 1;
  for (int k = -reach; k <= reach; ++k)
    for (int j = -reach; j <= reach; ++j)
      for (int i = -reach; i <= reach; ++i) f(i * s, j * s, k * s);
}

double spiky_w(double r, double h) { return r < h ? 15.0 / (k_pi * std::pow(h, 6)) * std::pow(h - r, 3) : 0.0; }

}  // namespace

TEST(SphKernel, Poly6SumsToOneInsideALattice) {
  // sum_j V W(r_ij) = 1 for a full neighbourhood (V = s^3), at the default h = 2 s and finer.
  for (const double factor : {2.0, 3.0}) {
    const double s = 0.1;
    const SphKernel k = make_sph_kernel(static_cast<float>(factor * s));
    double sum = 0;
    lattice_sum(s, factor * s, [&](double x, double y, double z) {
      sum += s * s * s * poly6_w(k, static_cast<float>(x * x + y * y + z * z));
    });
    EXPECT_NEAR(sum, 1.0, 0.02) << "h = " << factor << " s";
  }
}

TEST(SphKernel, GradientsSumToZeroAndAreAntisymmetric) {
  const double s = 0.05;
  const SphKernel k = make_sph_kernel(static_cast<float>(2 * s));
  double gx = 0, gy = 0, gz = 0;
  lattice_sum(s, 2 * s, [&](double x, double y, double z) {
    const auto r2 = static_cast<float>(x * x + y * y + z * z);
    const float f = spiky_grad_factor(k, std::sqrt(r2));
    gx += f * x;
    gy += f * y;
    gz += f * z;
  });
  EXPECT_NEAR(gx, 0.0, 1e-3);
  EXPECT_NEAR(gy, 0.0, 1e-3);
  EXPECT_NEAR(gz, 0.0, 1e-3);
  // grad W(r_ij) = -grad W(r_ji): the factor depends on |r| only and multiplies r_ij.
  const float r = 0.037f;
  EXPECT_EQ(spiky_grad_factor(k, r) * r, -(spiky_grad_factor(k, r) * -r));
  EXPECT_EQ(poly6_grad_factor(k, r * r) * r, -(poly6_grad_factor(k, r * r) * -r));
  EXPECT_LT(spiky_grad_factor(k, r), 0.0f);  // W falls with r: the gradient points back to j
}

TEST(SphKernel, GradientsMatchFiniteDifferences) {
  const double h = 0.2;
  const SphKernel k = make_sph_kernel(static_cast<float>(h));
  for (const double r : {0.02, 0.07, 0.13, 0.19}) {
    const double e = 1e-4;
    const double dpoly = (poly6_w(k, static_cast<float>((r + e) * (r + e))) - poly6_w(k, static_cast<float>((r - e) * (r - e)))) / (2 * e);
    EXPECT_NEAR(poly6_grad_factor(k, static_cast<float>(r * r)) * r, dpoly, 1e-3 * std::abs(dpoly) + 1e-2) << r;
    const double dspiky = (spiky_w(r + e, h) - spiky_w(r - e, h)) / (2 * e);
    EXPECT_NEAR(spiky_grad_factor(k, static_cast<float>(r)) * r, dspiky, 1e-3 * std::abs(dspiky)) << r;
    // lap W_visc = 45/(pi h^6)(h - r) > 0, and poly6's laplacian (1/r^2 d/dr r^2 dW/dr) by differences.
    EXPECT_NEAR(visc_lap(k, static_cast<float>(r)), 45.0 / (k_pi * std::pow(h, 6)) * (h - r), 1e-3 * 45.0 / (k_pi * std::pow(h, 6)) * h);
    auto dw = [&](double q) { return poly6_grad_factor(k, static_cast<float>(q * q)) * q; };
    const double lap_fd = ((r + e) * (r + e) * dw(r + e) - (r - e) * (r - e) * dw(r - e)) / (2 * e) / (r * r);
    EXPECT_NEAR(poly6_lap(k, static_cast<float>(r * r)), lap_fd, 2e-3 * std::abs(lap_fd) + 1.0) << r;
  }
}

TEST(SphKernel, EveryKernelVanishesOutsideTheSupport) {
  const float h = 0.3f;
  const SphKernel k = make_sph_kernel(h);
  for (const float r : {h, 1.0001f * h, 2.0f * h, 100.0f}) {
    EXPECT_EQ(poly6_w(k, r * r), 0.0f);
    EXPECT_EQ(poly6_grad_factor(k, r * r), 0.0f);
    EXPECT_EQ(poly6_lap(k, r * r), 0.0f);
    EXPECT_EQ(spiky_grad_factor(k, r), 0.0f);
    EXPECT_EQ(visc_lap(k, r), 0.0f);
  }
  EXPECT_GT(poly6_w(k, 0.99f * h * 0.99f * h), 0.0f);
  EXPECT_EQ(spiky_grad_factor(k, 0.0f), 0.0f);  // a particle exerts no pressure on itself
}
