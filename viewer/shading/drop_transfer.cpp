#include "viewer/shading/drop_transfer.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace rainflood::viewer {

namespace {
constexpr double k_pi = std::numbers::pi;
}

double fresnel_reflectance(double cos_i, double eta) {
  cos_i = std::clamp(cos_i, 0.0, 1.0);
  const double sin_t2 = (1 - cos_i * cos_i) / (eta * eta);
  if (sin_t2 >= 1) return 1;
  const double cos_t = std::sqrt(1 - sin_t2);
  const double rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
  const double rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
  return 0.5 * (rs * rs + rp * rp);
}

double fold_angle(double deviation) {
  const double a = std::fmod(std::abs(deviation), 2 * k_pi);
  return a > k_pi ? 2 * k_pi - a : a;
}

DropTransfer::DropTransfer(const DropTransferConfig& c)
    : m_power(static_cast<std::size_t>(c.bins), 0.0), m_intensity(static_cast<std::size_t>(c.bins), 0.0), m_width(k_pi / c.bins) {
  const double db = 1.0 / c.impact_samples;
  for (int k = 0; k < c.impact_samples; ++k) {
    const double b = (k + 0.5) * db;  // impact parameter = sin(gamma)
    const double share = 2 * b * db;  // of the disc's area
    const double gamma = std::asin(b);
    const double beta = std::asin(b / c.refractive_index);
    const double r = fresnel_reflectance(std::cos(gamma), c.refractive_index);
    const double t = 1 - r;
    double weight = r;
    for (int n = 1; n <= c.max_path; ++n) {
      double deviation = k_pi - 2 * gamma;
      if (n >= 2) {
        weight = n == 2 ? t * t : weight * r;
        deviation = 2 * (gamma - beta) + (n - 2) * (k_pi - 2 * beta);
      }
      const double theta = fold_angle(deviation);
      const auto bin = std::min<std::size_t>(m_power.size() - 1, static_cast<std::size_t>(theta / m_width));
      m_power[bin] += share * weight;
    }
  }
  for (std::size_t i = 0; i < m_power.size(); ++i) {
    const double a = static_cast<double>(i) * m_width, e = a + m_width;
    m_intensity[i] = m_power[i] / (2 * k_pi * (std::cos(a) - std::cos(e)));
  }
  m_zonal = sh_zonal_project([this](double theta) { return intensity(theta); }, 1024);
}

double DropTransfer::intensity(double theta) const {
  const double f = std::clamp(theta / m_width - 0.5, 0.0, static_cast<double>(m_intensity.size() - 1));
  const auto i = static_cast<std::size_t>(f);
  const std::size_t j = std::min(i + 1, m_intensity.size() - 1);
  const double w = f - static_cast<double>(i);
  return m_intensity[i] * (1 - w) + m_intensity[j] * w;
}

double DropTransfer::total_power() const {
  double s = 0;
  for (double p : m_power) s += p;
  return s;
}

}  // namespace rainflood::viewer
