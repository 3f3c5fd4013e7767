#include "rain/storm.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/text.hpp"

namespace rainflood::rain {
Hyetograph::Hyetograph(std::vector<HyetographPoint> points, Interpolation interpolation, const std::string& source)
    : m_points(std::move(points)), m_interp(interpolation) {
  for (std::size_t k = 0; k < m_points.size(); ++k) {
    const auto& p = m_points[k];
    if (!std::isfinite(p.time_s) || !std::isfinite(p.intensity_mm_h))
      throw ConfigError(source + ": point " + std::to_string(k + 1) + " is not a finite number");
    if (p.intensity_mm_h < 0)
      throw ConfigError(source + ": intensity " + core::format_number(p.intensity_mm_h) + " mm/h at t = " + core::format_number(p.time_s) +
                        " s is negative; expected >= 0");
    if (k > 0 && !(p.time_s > m_points[k - 1].time_s))
      throw ConfigError(source + ": time " + core::format_number(p.time_s) + " s does not follow " + core::format_number(m_points[k - 1].time_s) +
                        " s; expected strictly increasing times");
  }
  m_cumulative.assign(m_points.size(), 0.0);
  for (std::size_t k = 1; k < m_points.size(); ++k) {
    const double dt = m_points[k].time_s - m_points[k - 1].time_s;
    const double i0 = mm_per_h_to_m_per_s(m_points[k - 1].intensity_mm_h);
    const double i1 = mm_per_h_to_m_per_s(m_points[k].intensity_mm_h);
    m_cumulative[k] = m_cumulative[k - 1] + (m_interp == Interpolation::Step ? i0 * dt : 0.5 * (i0 + i1) * dt);
  }
}

Hyetograph Hyetograph::constant(double intensity_mm_h, double start_s, double end_s) {
  if (!(end_s > start_s))
    throw ConfigError("rain: end time " + core::format_number(end_s) + " s must be after start time " + core::format_number(start_s) + " s");
  return Hyetograph({{start_s, intensity_mm_h}, {end_s, 0.0}}, Interpolation::Step, "rain");
}

double Hyetograph::cumulative_depth_m(double t) const {
  if (m_points.empty() || t <= m_points.front().time_s) return 0.0;
  if (t >= m_points.back().time_s) return m_cumulative.back();
  const auto it = std::upper_bound(m_points.begin(), m_points.end(), t,
                                   [](double v, const HyetographPoint& p) { return v < p.time_s; });
  const std::size_t k = static_cast<std::size_t>(it - m_points.begin()) - 1;
  const double tau = t - m_points[k].time_s;
  const double i0 = mm_per_h_to_m_per_s(m_points[k].intensity_mm_h);
  if (m_interp == Interpolation::Step) return m_cumulative[k] + i0 * tau;
  const double i1 = mm_per_h_to_m_per_s(m_points[k + 1].intensity_mm_h);
  const double slope = (i1 - i0) / (m_points[k + 1].time_s - m_points[k].time_s);
  return m_cumulative[k] + i0 * tau + 0.5 * slope * tau * tau;
}

double Hyetograph::intensity_m_s(double t) const {
  if (m_points.empty() || t < m_points.front().time_s || t >= m_points.back().time_s) return 0.0;
  const auto it = std::upper_bound(m_points.begin(), m_points.end(), t,
                                   [](double v, const HyetographPoint& p) { return v < p.time_s; });
  const std::size_t k = static_cast<std::size_t>(it - m_points.begin()) - 1;
  const double i0 = mm_per_h_to_m_per_s(m_points[k].intensity_mm_h);
  if (m_interp == Interpolation::Step) return i0;
  const double i1 = mm_per_h_to_m_per_s(m_points[k + 1].intensity_mm_h);
  return i0 + (i1 - i0) * (t - m_points[k].time_s) / (m_points[k + 1].time_s - m_points[k].time_s);
}

double Hyetograph::next_breakpoint(double t) const {
  for (const auto& p : m_points)
    if (p.time_s > t) return p.time_s;
  return std::numeric_limits<double>::infinity();
}

Hyetograph read_hyetograph_csv(const std::filesystem::path& path, Interpolation interpolation) {
  std::vector<HyetographPoint> points;
  for (const auto& row : core::read_two_column_csv(path, "rain.hyetograph", "time_s,intensity_mm_h"))
    points.push_back({row[0], row[1]});
  return Hyetograph(std::move(points), interpolation, "rain.hyetograph: '" + path.string() + "'");
}

double Storm::next_breakpoint(double t) const {
  if (!gridded()) return uniform.next_breakpoint(t);
  for (const auto& f : frames) {
    if (f.start_s > t) return f.start_s;
    if (f.end_s > t) return f.end_s;
  }
  return std::numeric_limits<double>::infinity();
}

int Storm::frame_at(double t) const {
  for (std::size_t k = 0; k < frames.size(); ++k)
    if (t >= frames[k].start_s && t < frames[k].end_s) return static_cast<int>(k);
  return -1;
}

void Storm::validate(const std::string& source) const {
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const auto& f = frames[k];
    if (!(f.end_s > f.start_s))
      throw ConfigError(source + ": frame " + std::to_string(k + 1) + " ends at " + core::format_number(f.end_s) +
                        " s, not after its start " + core::format_number(f.start_s) + " s");
    if (k > 0 && f.start_s < frames[k - 1].end_s)
      throw ConfigError(source + ": frame " + std::to_string(k + 1) + " starts at " + core::format_number(f.start_s) +
                        " s, before the previous frame ends (" + core::format_number(frames[k - 1].end_s) +
                        " s); expected times in order");
    for (float v : f.intensity_m_s.data)
      if (v < 0)
        throw ConfigError(source + ": frame " + std::to_string(k + 1) + " holds a negative intensity (" +
                          core::format_number(v * 3.6e6) + " mm/h); expected >= 0");
  }
}

}  // namespace rainflood::rain
