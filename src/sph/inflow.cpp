#include "sph/inflow.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/text.hpp"
#include "sph/births.hpp"

namespace rainflood::sph {
namespace {

constexpr double k_m3_s_as_mm_h = 3.6e6;  // q [m^3/s] stored as an "intensity" whose m/s value is q

}  // namespace

Hydrograph::Hydrograph(std::vector<HydrographPoint> points, rain::Interpolation interpolation, const std::string& source) {
  std::vector<rain::HyetographPoint> series;
  for (std::size_t k = 0; k < points.size(); ++k) {
    const auto& p = points[k];
    if (!std::isfinite(p.time_s) || !std::isfinite(p.discharge_m3_s))
      throw ConfigError(source + ": point " + std::to_string(k + 1) + " is not a finite number");
    if (p.discharge_m3_s < 0)
      throw ConfigError(source + ": discharge " + core::format_number(p.discharge_m3_s) + " m^3/s at t = " + core::format_number(p.time_s) +
                        " s is negative; expected >= 0");
    if (k > 0 && !(p.time_s > points[k - 1].time_s))
      throw ConfigError(source + ": time " + core::format_number(p.time_s) + " s does not follow " + core::format_number(points[k - 1].time_s) +
                        " s; expected strictly increasing times");
    series.push_back({p.time_s, p.discharge_m3_s * k_m3_s_as_mm_h});
  }
  m_series = rain::Hyetograph(std::move(series), interpolation, source);
}

double Hydrograph::cumulative_volume_m3(double t) const { return m_series.cumulative_depth_m(t); }
double Hydrograph::discharge_m3_s(double t) const { return m_series.intensity_m_s(t); }

Hydrograph read_hydrograph_csv(const std::filesystem::path& path, rain::Interpolation interpolation,
                               const std::string& key) {
  std::vector<HydrographPoint> points;
  for (const auto& row : core::read_two_column_csv(path, key, "time_s,discharge_m3_s")) points.push_back({row[0], row[1]});
  return Hydrograph(std::move(points), interpolation, key + ": '" + path.string() + "'");
}

InflowSet::InflowSet(std::vector<InflowSource> sources, physics::VolumeCount particle_volume)
    : m_sources(std::move(sources)), m_particle_volume(particle_volume) {
  m_remainder.assign(m_sources.size(), 0);
  m_booked.assign(m_sources.size(), 0);
}

physics::VolumeTotal InflowSet::remainder() const {
  physics::VolumeTotal sum = 0;
  for (auto r : m_remainder) sum += r;
  return sum;
}

void InflowSet::advance(double t_end, const BirthContext& where, ParticleBatch& out) {
  for (std::size_t k = 0; k < m_sources.size(); ++k) {
    const InflowSource& src = m_sources[k];
    // Booked volume telescopes: the counts of [0, t] are llround(integral), so no rounding accumulates.
    const auto total = static_cast<physics::VolumeTotal>(
        std::llround(src.hydrograph.cumulative_volume_m3(t_end) / physics::k_volume_unit_m3));
    const physics::VolumeTotal add = total > m_booked[k] ? total - m_booked[k] : 0;
    m_booked[k] += add;
    m_delivered += add;
    m_remainder[k] += static_cast<physics::VolumeCount>(add);
    const auto count = static_cast<std::int64_t>(m_remainder[k] / m_particle_volume);
    if (count == 0) continue;
    m_remainder[k] -= static_cast<physics::VolumeCount>(count) * m_particle_volume;
    const double width = where.dx * where.bed->nx;
    const double height = where.dy * where.bed->ny;
    for (std::int64_t i = 0; i < count; ++i) {
      // Along a line: evenly spread; at a point: all at it.
      const double u = (static_cast<double>(i) + 0.5) / static_cast<double>(count);
      const double x = std::clamp(src.x0 + u * (src.x1 - src.x0), 0.0, width * (1 - 1e-7));
      const double y = std::clamp(src.y0 + u * (src.y1 - src.y0), 0.0, height * (1 - 1e-7));
      const bool line = src.x1 != src.x0 || src.y1 != src.y0;
      if (line) {
        place_point_births(out, 1, x, y, *where.bed, *where.column_top, where.datum, where.dx, where.dy, where.spacing,
                           where.seed, where.step, static_cast<std::uint32_t>(k * 65536 + static_cast<std::size_t>(i)));
      } else {
        place_point_births(out, count, x, y, *where.bed, *where.column_top, where.datum, where.dx, where.dy,
                           where.spacing, where.seed, where.step, static_cast<std::uint32_t>(k));
        break;
      }
    }
  }
  m_time = t_end;
}

}  // namespace rainflood::sph
