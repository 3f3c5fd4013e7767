#pragma once
// Infiltration: the soil's share of the storm (docs/infiltration.md). Per DEM cell, a loss model says
// how much water the cell can take over a step; the engines give it only the water the cell holds (the
// rain waiting on it, then its particles' water), and every count it takes is booked here, so the
// balance rain + inflow = held + outflow + waiting + infiltrated stays exact in integer units.
//   - "constant": an initial loss [m], taken at once, then a constant rate [m/s];
//   - "green_ampt": Green-Ampt with Ks [m/s], suction head psi [m] and moisture deficit dtheta [-].
//     A cell's capacity over a step follows the ponded curve from its own cumulative infiltration F
//     (the implicit equation, solved to round-off), so the unponded phase (rain slower than the
//     capacity: all of it enters) and ponding come out of min(capacity, water) as in Mein and Larson.
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "core/grid.hpp"
#include "physics/volume_units.hpp"
#include "scenario/scenario.hpp"

namespace rainflood::soil {

/// The engines hand the soil its water at least this often [s] of simulated time (a dry domain's flow
/// would otherwise wait up to a minute), so that ponding is timed to a few seconds.
inline constexpr double k_soil_interval_s = 2.0;

enum class LossModel { None, Constant, GreenAmpt };

/// "none", "constant", "green_ampt"; @throws ConfigError naming `key` for another name
LossModel loss_model_of(const std::string& name, const std::string& key);
std::string name_of(LossModel m);

/// The loss model's parameters per DEM cell (SI units); only the model's own grids are filled.
struct SoilParameters {
  LossModel model = LossModel::None;
  core::Grid<float> initial_loss_m;  ///< constant: taken before the rate applies [m]
  core::Grid<float> rate_m_s;        ///< constant: the continuing loss rate [m/s]
  core::Grid<float> ks_m_s;          ///< Green-Ampt: saturated hydraulic conductivity [m/s]
  core::Grid<float> psi_m;           ///< Green-Ampt: wetting-front suction head [m]
  core::Grid<float> dtheta;          ///< Green-Ampt: moisture deficit [-], 0..1
};

/// One parameter of a loss model as the user gives it: a uniform value, optionally a raster per cell,
/// and its column in a land-cover table (all in the units of `column`, e.g. mm/h).
struct ParameterSource {
  std::string column;       ///< "ks_mm_h": the scenario key infiltration.<column without unit> and the table column
  std::string raster_key;   ///< "infiltration.ks_raster"
  double uniform = 0;       ///< in the column's unit
  std::string raster;       ///< path, or empty
  double to_si = 1;         ///< the column's unit in SI (mm/h -> m/s: 1 / 3.6e6)
  double max = 1e30;        ///< largest allowed value, in the column's unit
  core::Grid<float> SoilParameters::*grid = nullptr;
};

/// What the scenario says of the soil (infiltration.*), before any raster is read.
struct SoilSettings {
  LossModel model = LossModel::None;
  std::vector<ParameterSource> parameters;  ///< the model's own, in the table's column names
  std::string landcover_raster, landcover_table;
};

/// @param sc the scenario's infiltration.* keys
SoilSettings settings_of(const scenario::Scenario& sc);
/// Every parameter uniform on an nx x ny grid (the rasters are gis::read_soil's).
SoilParameters uniform_parameters(const SoilSettings& s, int nx, int ny);

/// Green-Ampt under ponding: the cumulative infiltration [m] reached from F [m] after dt [s], the root
/// F2 >= F of F2 - F - P ln((F2 + P) / (F + P)) = ks dt, with P = psi dtheta [m] (Newton's method from
/// above, where the left side is convex; exact to round-off).
double green_ampt_after(double F, double ks_m_s, double P_m, double dt_s);

/// Everything the soil needs to continue bit for bit (checkpoints).
struct SoilState {
  std::vector<physics::VolumeCount> infiltrated;  ///< per cell so far [counts]
  std::vector<physics::VolumeCount> credit;       ///< the 3D engine's capacity not yet a whole particle [counts]
};

class Soil {
public:
  Soil() = default;
  /// @param valid the DEM's valid cells (nodata takes nothing); @param cell_area_m2 dx dy
  Soil(SoilParameters params, const core::Grid<std::uint8_t>& valid, double cell_area_m2);

  [[nodiscard]] bool active() const { return m_params.model != LossModel::None; }
  /// How long an engine may leave its flow (and so the soil) waiting [s]: its stable step, and with an
  /// active soil at most k_soil_interval_s.
  [[nodiscard]] double catch_up_within(double stable_dt_s) const {
    return active() ? std::min(stable_dt_s, k_soil_interval_s) : stable_dt_s;
  }
  [[nodiscard]] LossModel model() const { return m_params.model; }
  /// The most each cell can take over the next dt [s], from what it has taken so far [counts].
  [[nodiscard]] core::Grid<physics::VolumeCount> capacity(double dt_s) const;
  /// Books what the cells took: infiltrated[c] += taken[c].
  void book(const core::Grid<physics::VolumeCount>& taken);
  /// Every cell's infiltration so far [counts].
  [[nodiscard]] physics::VolumeTotal total() const { return m_total; }
  /// The cumulative infiltration per cell [m of water]; NaN at nodata.
  [[nodiscard]] core::Grid<float> infiltrated_depth_m() const;
  /// The 3D engine's per-cell credit (capacity banked while water touches the bed) [counts].
  [[nodiscard]] std::vector<physics::VolumeCount>& credit() { return m_state.credit; }

  [[nodiscard]] SoilState save_state() const { return m_state; }
  /// @throws ConfigError when the state is of another grid
  void restore_state(const SoilState& s);
  /// One line for the run's log: the model and the range of its parameters.
  [[nodiscard]] std::string describe() const;

private:
  SoilParameters m_params;
  core::Grid<std::uint8_t> m_valid;
  double m_cell_area = 1;
  SoilState m_state;
  physics::VolumeTotal m_total = 0;
};

/// A land-cover table (CSV): a header `class,<column>,...` and one row per class code.
struct LandCoverTable {
  std::vector<std::string> columns;         ///< the parameter columns, in the file's order
  std::vector<std::int64_t> classes;        ///< class codes
  std::vector<std::vector<double>> values;  ///< [row][column]
  /// The value of `column` for `code`; @throws InputError naming the file, the class and the column
  [[nodiscard]] double value(std::int64_t code, const std::string& column, const std::string& file) const;
  [[nodiscard]] bool has_column(const std::string& column) const;
};

/// @throws InputError naming `key`, the file, the line and what was expected
LandCoverTable read_land_cover_table(const std::string& path, const std::string& key);

}  // namespace rainflood::soil
