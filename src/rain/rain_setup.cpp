#include "rain/rain_setup.hpp"

#include <cmath>
#include <sstream>

#include "core/error.hpp"
#include "physics/rain_drop.hpp"
#include "terrain/terrain.hpp"

namespace rainflood::rain {
namespace {

void require(bool ok, const std::string& key, double value, const std::string& expected) {
  if (ok) return;
  std::ostringstream msg;
  msg << "rain." << key << " = " << value << ": expected " << expected;
  throw ConfigError(msg.str());
}

constexpr double k_gravity = 9.81;  // [m/s^2], DESIGN.md §6

}  // namespace

RainSetup make_rain_setup(const terrain::Terrain& terrain, const RainConfig& c, const RainArea& area) {
  require(c.drop_diameter_mm >= 0.1 && c.drop_diameter_mm <= 8.0, "drop_diameter_mm", c.drop_diameter_mm, "0.1..8 mm");
  require(c.terminal_velocity_m_s >= 0 && c.terminal_velocity_m_s <= 30, "terminal_velocity_m_s",
          c.terminal_velocity_m_s, "0 (from the diameter) or up to 30 m/s");
  require(c.birth_height_m > 0 && c.birth_height_m <= 5000, "birth_height_m", c.birth_height_m, "0 < h <= 5000 m");
  require(c.birth_jitter_m >= 0 && c.birth_jitter_m <= 1000, "birth_jitter_m", c.birth_jitter_m, "0..1000 m");
  require(std::abs(c.wind_east_m_s) <= 60, "wind_east_m_s", c.wind_east_m_s, "-60..60 m/s");
  require(std::abs(c.wind_north_m_s) <= 60, "wind_north_m_s", c.wind_north_m_s, "-60..60 m/s");
  require(c.velocity_jitter_m_s >= 0 && c.velocity_jitter_m_s <= 20, "velocity_jitter_m_s", c.velocity_jitter_m_s,
          "0..20 m/s");
  require(c.site_spacing_m >= 0, "site_spacing_m", c.site_spacing_m, ">= 0 m (0 = DEM cell size)");

  RainSetup s;
  s.config = c;
  s.domain_width_m = terrain.width();
  s.domain_height_m = terrain.height();
  const double spacing_x = c.site_spacing_m > 0 ? c.site_spacing_m : terrain.dx;
  const double spacing_y = c.site_spacing_m > 0 ? c.site_spacing_m : terrain.dy;
  s.site_nx = std::max(1, static_cast<int>(std::lround(s.domain_width_m / spacing_x)));
  s.site_ny = std::max(1, static_cast<int>(std::lround(s.domain_height_m / spacing_y)));
  const double sites = static_cast<double>(s.site_nx) * s.site_ny;
  if (sites > 4.0e9)
    throw ConfigError("rain.site_spacing_m = " + std::to_string(c.site_spacing_m) + ": gives " +
                      std::to_string(sites) + " birth sites; expected at most 4e9");
  s.site_dx = s.domain_width_m / s.site_nx;
  s.site_dy = s.domain_height_m / s.site_ny;

  s.terminal_velocity_m_s =
      c.terminal_velocity_m_s > 0 ? c.terminal_velocity_m_s : physics::terminal_velocity_atlas1973(c.drop_diameter_mm);
  s.relaxation_time_s = s.terminal_velocity_m_s / k_gravity;
  const terrain::TerrainStats stats = terrain::compute_stats(terrain);
  s.fill_low_z = stats.max_elevation;
  s.birth_z = stats.max_elevation + c.birth_height_m;

  if (area.kind == RainArea::Kind::Mask &&
      (area.mask.nx != terrain.nx() || area.mask.ny != terrain.ny()))
    throw ConfigError("rain.area_mask: the mask is " + std::to_string(area.mask.nx) + " x " +
                      std::to_string(area.mask.ny) + " cells; expected the terrain grid, " +
                      std::to_string(terrain.nx()) + " x " + std::to_string(terrain.ny()));
  if (area.kind == RainArea::Kind::Rectangle && !(area.x_max > area.x_min && area.y_max > area.y_min))
    throw ConfigError("rain.area: the rectangle is empty; expected x_min < x_max and y_min < y_max");

  for (int sy = 0; sy < s.site_ny; ++sy) {
    for (int sx = 0; sx < s.site_nx; ++sx) {
      const auto site = static_cast<std::uint32_t>(sy) * static_cast<std::uint32_t>(s.site_nx) + static_cast<std::uint32_t>(sx);
      double x = 0;
      double y = 0;
      s.site_centre(site, x, y);
      bool active = true;
      if (area.kind == RainArea::Kind::Rectangle) {
        active = x >= area.x_min && x < area.x_max && y >= area.y_min && y < area.y_max;
      } else if (area.kind == RainArea::Kind::Mask) {
        const int ix = std::min(terrain.nx() - 1, static_cast<int>(x / terrain.dx));
        const int iy = std::min(terrain.ny() - 1, static_cast<int>(y / terrain.dy));
        active = area.mask.at(ix, iy) != 0;
      }
      if (active) s.drop_site.push_back(site);
    }
  }
  if (s.drop_site.empty()) throw ConfigError("rain.area: no birth site lies inside the rainfall area");
  s.all_drops = static_cast<std::int64_t>(s.drop_site.size());
  return s;
}

RainSetup share_of_drops(const RainSetup& whole, int rank, int ranks) {
  if (whole.split()) throw Error("rain: share_of_drops needs the whole run's drops");
  if (ranks < 1 || rank < 0 || rank >= ranks) throw Error("rain: share_of_drops: rank " + std::to_string(rank) + " of " + std::to_string(ranks));
  const std::int64_t n = whole.all_drops;
  const std::int64_t lo = n * rank / ranks;
  const std::int64_t hi = n * (rank + 1) / ranks;
  RainSetup part = whole;
  part.drop_site.assign(whole.drop_site.begin() + lo, whole.drop_site.begin() + hi);
  part.first_drop = lo;
  return part;
}

RainConfig config_of(const scenario::Scenario& sc) {
  RainConfig rc;
  rc.drop_diameter_mm = sc.drop_diameter_mm;
  rc.wind_east_m_s = sc.wind_east_m_s;
  rc.wind_north_m_s = sc.wind_north_m_s;
  rc.birth_height_m = sc.birth_height_m;
  rc.site_spacing_m = sc.site_spacing_m;
  rc.seed = static_cast<std::uint64_t>(sc.seed);
  return rc;
}

}  // namespace rainflood::rain
