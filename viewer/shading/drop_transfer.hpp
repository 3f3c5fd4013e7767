#pragma once
// The radiance transfer function (RTF) of a spherical rain drop (paper II-D after Wang et al.;
// DESIGN.md §5). Parallel light of unit power falls on the drop; a ray entering at incidence gamma
// (impact parameter sin gamma, uniform over the drop's disc) leaves after direct reflection (path
// n = 1, power R) or after n - 2 internal reflections (n >= 2, power T^2 R^(n-2)), turned by
// D_1 = pi - 2 gamma, D_n = 2 (gamma - beta) + (n - 2)(pi - 2 beta), with sin gamma = eta sin beta and
// R the unpolarised Fresnel reflectance (the same inside, at beta). The outgoing polar angle from the
// propagation direction is the triangle wave of D folded into [0, pi]. Summing to n = 9 leaves 0.017 %
// of the power (measured; the paper says about 0.2 %). By reversibility this is also the share of the
// light from direction omega that leaves towards a viewer looking along d, at angle acos(omega . d).
#include <vector>

#include "viewer/shading/spherical_harmonics.hpp"

namespace rainflood::viewer {

/// Unpolarised Fresnel reflectance at incidence cos_i from a medium into one eta times denser.
double fresnel_reflectance(double cos_i, double eta);

/// theta folded into [0, pi]: the polar angle of a ray turned by `deviation` [rad].
double fold_angle(double deviation);

struct DropTransferConfig {
  double refractive_index = 1.333;  ///< water at visible wavelengths
  int max_path = 9;                 ///< n_max
  int bins = 360;                   ///< polar bins over [0, pi]
  int impact_samples = 200000;      ///< midpoint rule over the impact parameter
};

class DropTransfer {
public:
  explicit DropTransfer(const DropTransferConfig& config = {});
  /// Outgoing power per steradian [1/sr] at polar angle theta [rad] from the propagation direction,
  /// for unit incident power; linear between bin centres.
  [[nodiscard]] double intensity(double theta) const;
  /// Power per polar bin (sums to total_power()).
  [[nodiscard]] const std::vector<double>& bin_power() const { return m_power; }
  [[nodiscard]] double bin_width() const { return m_width; }
  /// Integral of the intensity over the sphere: at most 1, the incident power.
  [[nodiscard]] double total_power() const;
  /// The zonal SH coefficients of intensity(theta) about the propagation direction.
  [[nodiscard]] ZonalVector zonal() const { return m_zonal; }

private:
  std::vector<double> m_power;
  std::vector<double> m_intensity;
  double m_width;
  ZonalVector m_zonal;
};

}  // namespace rainflood::viewer
