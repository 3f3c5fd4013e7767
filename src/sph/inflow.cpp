#include "sph/inflow.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/text.hpp"
#include "physics/birth_place.hpp"
#include "physics/philox.hpp"
#include "physics/sph_particle.hpp"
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
  m_births.assign(m_sources.size(), 0);
}

physics::VolumeTotal InflowSet::remainder() const {
  physics::VolumeTotal sum = 0;
  for (auto r : m_remainder) sum += r;
  return sum;
}

namespace {

/// A source's birth slots: an n_along x n_across lattice of spacing ~s in the frame of its line
/// (a point source: a square along x), and the scrambled order in which births take them.
struct SlotLattice {
  double ox = 0, oy = 0;    ///< the lattice's corner [m, local]
  double ax = 1, ay = 0;    ///< unit vector along the line
  double cx = 0, cy = 1;    ///< unit vector across
  double step_along = 1, step_across = 1;  ///< [m]
  int n_along = 1, n_across = 1;
  std::uint64_t stride = 1;  ///< coprime with the slot count, near its golden section

  [[nodiscard]] std::uint64_t slots() const { return static_cast<std::uint64_t>(n_along) * static_cast<std::uint64_t>(n_across); }
  /// The slot of the k-th birth since the start.
  [[nodiscard]] std::uint64_t slot_of(std::uint64_t k) const { return (k * stride) % slots(); }
  void centre(std::uint64_t slot, double& x, double& y) const {
    const double a = (static_cast<double>(slot % static_cast<std::uint64_t>(n_along)) + 0.5) * step_along;
    const double c = (static_cast<double>(slot / static_cast<std::uint64_t>(n_along)) + 0.5) * step_across;
    x = ox + a * ax + c * cx;
    y = oy + a * ay + c * cy;
  }
  /// Whether (x, y) lies in the lattice, and the slot (ia along, ic across) whose square holds it.
  [[nodiscard]] bool index(double x, double y, int& ia, int& ic) const {
    const double a = (x - ox) * ax + (y - oy) * ay, c = (x - ox) * cx + (y - oy) * cy;
    ia = static_cast<int>(std::floor(a / step_along));
    ic = static_cast<int>(std::floor(c / step_across));
    return ia >= 0 && ia < n_along && ic >= 0 && ic < n_across;
  }
};

SlotLattice slot_lattice(const InflowSource& src, double cell, double s) {
  SlotLattice l;
  const double len = std::hypot(src.x1 - src.x0, src.y1 - src.y0);
  const bool line = len > 0;
  const double along = line ? len : cell;
  if (line) {
    l.ax = (src.x1 - src.x0) / len;
    l.ay = (src.y1 - src.y0) / len;
  }
  l.cx = -l.ay;
  l.cy = l.ax;
  l.n_along = std::max(1, static_cast<int>(std::floor(along / s)));
  l.n_across = std::max(1, static_cast<int>(std::floor(cell / s)));
  l.step_along = along / l.n_along;
  l.step_across = cell / l.n_across;
  const double mx = line ? 0.5 * (src.x0 + src.x1) : src.x0, my = line ? 0.5 * (src.y0 + src.y1) : src.y0;
  l.ox = mx - 0.5 * along * l.ax - 0.5 * cell * l.cx;
  l.oy = my - 0.5 * along * l.ay - 0.5 * cell * l.cy;
  const std::uint64_t n = l.slots();
  auto coprime = [n](std::uint64_t k) {
    std::uint64_t a = n, b = k;
    while (b) a = std::exchange(b, a % b);
    return a == 1;
  };
  const auto golden = static_cast<std::uint64_t>(std::llround(0.6180339887 * static_cast<double>(n)));
  for (std::uint64_t d = 0; d < n; ++d) {
    if (golden + d < n && golden + d > 0 && coprime(golden + d)) {
      l.stride = golden + d;
      break;
    }
    if (golden > d && golden - d > 0 && coprime(golden - d)) {
      l.stride = golden - d;
      break;
    }
  }
  return l;
}

}  // namespace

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

    const double s = where.spacing;
    const SlotLattice lat = slot_lattice(src, std::max(where.dx, where.dy), s);
    // The highest particle top per slot [m above datum].
    const auto na = static_cast<std::size_t>(lat.n_along), nc = static_cast<std::size_t>(lat.n_across);
    std::vector<float> top(na * nc, -std::numeric_limits<float>::infinity());
    if (where.water) {
      const ParticleBatch& w = *where.water;
      for (std::size_t i = 0; i < w.size(); ++i) {
        int ia = 0, ic = 0;
        if (!lat.index(w.x[i], w.y[i], ia, ic)) continue;
        float& t = top[static_cast<std::size_t>(ic) * na + static_cast<std::size_t>(ia)];
        t = std::max(t, w.z[i] + 0.5f * static_cast<float>(s));
      }
    }
    const physics::BedView bed = plain_bed(*where.bed, where.dx, where.dy);
    const auto width = static_cast<float>(where.dx * where.bed->nx), height = static_cast<float>(where.dy * where.bed->ny);
    const auto slots = lat.slots();
    for (std::int64_t i = 0; i < count; ++i) {
      const std::uint64_t n = m_births[k]++;
      const std::uint64_t slot = lat.slot_of(n);
      double sx = 0, sy = 0;
      lat.centre(slot, sx, sy);
      const physics::Philox4 r = physics::philox4x32({{static_cast<std::uint32_t>(n), static_cast<std::uint32_t>(n >> 32),
                                                       static_cast<std::uint32_t>(k), 3}},
                                                     static_cast<std::uint32_t>(where.seed),
                                                     static_cast<std::uint32_t>(where.seed >> 32));
      const auto fs = static_cast<float>(s);
      const float x = std::clamp(static_cast<float>(sx) + (physics::uniform01(r.v[0]) - 0.5f) * 0.5f * fs, 0.0f, width * 0.9999999f);
      const float y = std::clamp(static_cast<float>(sy) + (physics::uniform01(r.v[1]) - 0.5f) * 0.5f * fs, 0.0f, height * 0.9999999f);
      // A slot used more than once in this call stacks its births a layer apart.
      const auto layer = static_cast<float>(static_cast<std::uint64_t>(i) / slots);
      const float z = physics::birth_start_height(bed, top[slot], x, y, fs) + layer * fs;
      out.push(x, y, z);
    }
  }
  m_time = t_end;
}

}  // namespace rainflood::sph
