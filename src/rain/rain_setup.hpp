#pragma once
// Where drops are born and how they move: built once per run from the terrain and the scenario.
#include <cstdint>
#include <string>
#include <vector>

#include "core/grid.hpp"
#include "scenario/scenario.hpp"
#include "terrain/terrain.hpp"

namespace rainflood::rain {

/// Scenario parameters of the rain model (units in the names; docs/configuration.md lists them).
struct RainConfig {
  double drop_diameter_mm = 2.0;        ///< sets the terminal velocity (Atlas et al. 1973)
  double terminal_velocity_m_s = 0.0;   ///< > 0 overrides the diameter's terminal velocity
  double birth_height_m = 30.0;         ///< births this far above the highest terrain [m]
  double birth_jitter_m = 10.0;         ///< births spread over this height range [m], desynchronising drops
  double wind_east_m_s = 0.0;
  double wind_north_m_s = 0.0;
  double velocity_jitter_m_s = 0.3;     ///< random horizontal velocity at birth, uniform in +-this
  double site_spacing_m = 0.0;          ///< birth-site mesh spacing; 0 = the DEM cell size (one site per cell)
  bool drag = true;                     ///< false: the paper's eq. 23 (free fall, no air drag)
  std::uint64_t seed = 1;
};

/// The part of the domain it rains on, in local metres (x east of the west edge, y south of the north edge).
struct RainArea {
  enum class Kind { Whole, Rectangle, Mask } kind = Kind::Whole;
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;  ///< Rectangle [m]
  core::Grid<std::uint8_t> mask;                      ///< Mask: on the terrain grid, non-zero = rain
};

/// The birth-site mesh and every derived per-run constant. Backends only read this.
struct RainSetup {
  RainConfig config;
  int site_nx = 0, site_ny = 0;      ///< site mesh over the whole domain
  double site_dx = 0, site_dy = 0;   ///< [m]
  std::vector<std::uint32_t> drop_site;  ///< one drop per active site: its site index (this rank's share)
  std::int64_t first_drop = 0;           ///< the run's index of drop_site[0] (0 unless split over ranks)
  std::int64_t all_drops = 0;            ///< the drops of the whole run, on every rank together
  double terminal_velocity_m_s = 0;
  double relaxation_time_s = 0;      ///< tau = v_t / g
  double birth_z = 0;                ///< [m]
  double fill_low_z = 0;             ///< initial fill spreads drops down to here (the highest terrain) [m]
  double domain_width_m = 0, domain_height_m = 0;

  [[nodiscard]] double site_area_m2() const { return site_dx * site_dy; }
  /// The rainfall area as discretised by the active sites [m^2]: the A of "I A t".
  [[nodiscard]] double rain_area_m2() const { return static_cast<double>(all_drops) * site_area_m2(); }
  /// The drops this model steps (all of them unless split over ranks).
  [[nodiscard]] std::int64_t drop_count() const { return static_cast<std::int64_t>(drop_site.size()); }
  [[nodiscard]] bool split() const { return drop_count() != all_drops; }
  /// Centre of site s [m, local frame].
  void site_centre(std::uint32_t s, double& x, double& y) const {
    x = (static_cast<double>(s % static_cast<std::uint32_t>(site_nx)) + 0.5) * site_dx;
    y = (static_cast<double>(s / static_cast<std::uint32_t>(site_nx)) + 0.5) * site_dy;
  }
};

/// Builds the site mesh and the active sites. Throws ConfigError naming the key for bad values.
RainSetup make_rain_setup(const terrain::Terrain& terrain, const RainConfig& config, const RainArea& area);

/// Rank `rank`'s share of the drops of `whole` (one of `ranks` contiguous ranges of about equal size, in
/// the sites' row-major order). A drop's path depends only on its number in the run, so the shares of
/// all ranks together step exactly the drops of `whole`.
RainSetup share_of_drops(const RainSetup& whole, int rank, int ranks);

/// The drops' settings from a scenario's rain.* keys (drop diameter, wind, birth height, site spacing, seed).
RainConfig config_of(const scenario::Scenario& sc);

}  // namespace rainflood::rain
