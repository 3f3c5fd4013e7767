#pragma once
// A run's scenario and the one registry of its parameters (name, unit, default, range, help). The
// registry feeds the TOML reader (src/app/scenario_file.cpp), the command-line flags, the validation,
// `rainflood run --help` and docs/scenario.md (`rainflood scenario-doc`).
#include <cstdint>
#include <functional>
#include <string>
#include <variant>
#include <vector>

namespace rainflood::scenario {

struct InflowEntry {
  std::string name;
  double x = 0, y = 0;          ///< in the DEM's CRS units
  double x_end = 0, y_end = 0;  ///< line sources; equal to x, y for a point
  std::string hydrograph;       ///< CSV time_s,discharge_m3_s
  std::string interpolation = "linear";
};

struct Scenario {
  // [dem]
  std::string dem, crs;
  // [run]
  std::string out = "rainflood_run";
  std::string backend = "auto";
  std::string engine = "shallow";  ///< "shallow" (depth-integrated SPH) or "sph3d" (the paper's 3D SPH)
  double end_hours = 2.0;
  double rain_dt_s = 0.1;
  double output_every_s = 0.0;  ///< 0 = the run's length over ten, at most 600 s (resolved_output_every_s)
  bool output_every_fitted = false;  ///< output_every_s was 0 and has been fitted to the run (not a key)
  double memory_limit_gib = 0.0;
  std::int64_t seed = 1;
  // [rain]
  double rain_mm_h = 50.0;
  double rain_start_s = 0.0;
  double rain_hours = 1.0;
  std::string hyetograph, hyetograph_interpolation = "step", rain_grid, rain_grid_variable = "rain", rain_grid_list,
      area_mask;
  double drop_diameter_mm = 2.0;
  double wind_east_m_s = 0.0, wind_north_m_s = 0.0;
  double birth_height_m = 30.0;
  double site_spacing_m = 0.0;
  // [sph]
  double spacing_m = 0.0;
  double support_factor = 2.0;
  double expected_depth_m = 1.0;
  double expected_speed_m_s = 3.0;
  double sound_speed_m_s = 0.0;
  double artificial_viscosity = 0.05;
  bool surface_tension = false;
  double sigma_n_m = 0.0728;
  double restitution = 0.2;
  double manning_n = 0.03;
  std::string manning_raster;  ///< Manning's n per cell (a raster); its nodata cells take manning_n
  double cfl = 0.4;
  std::string edges = "open", nodata = "open";
  // [shallow]
  double sw_resolution_m = 0.0;
  double sw_birth_depth_m = 0.001;
  double sw_cfl = 0.3;
  double sw_smoothing_ratio = 1.3;
  double sw_viscosity_alpha = 1.0;
  bool sw_adaptive = false;      ///< particle sizes follow the flow, between resolution_m and coarsest_m
  double sw_coarsest_m = 0.0;    ///< the coarsest particle size [m]; 0 = 8 x the finest
  // [infiltration]
  std::string infiltration_model = "none";  ///< "none", "constant" or "green_ampt"
  double initial_loss_mm = 0.0, loss_rate_mm_h = 0.0;
  double ks_mm_h = 10.0, psi_mm = 110.0, dtheta = 0.3;
  std::string initial_loss_raster, loss_rate_raster, ks_raster, psi_raster, dtheta_raster;
  std::string landcover_raster, landcover_table;
  // [carpet]
  std::int64_t carpet_cells_per_dem_cell = 4;
  // [products]
  double arrival_threshold_m = 0.05;
  double wet_threshold_m = 0.005;
  // [[inflow]]
  std::vector<InflowEntry> inflows;
};

using Value = std::variant<bool, std::int64_t, double, std::string>;

struct Parameter {
  std::string key;    ///< "section.name"
  std::string unit;   ///< "h", "m", "mm/h", "" ...
  std::string kind;   ///< "number", "integer", "bool", "text", "file", "choice"
  std::string def;    ///< default, as text
  double min = 0, max = 0;           ///< numbers and integers (inclusive)
  bool min_exclusive = false;
  std::vector<std::string> choices;  ///< choice
  std::string help;
  std::function<void(Scenario&, const Value&, const std::string& where)> set;
  std::function<std::string(const Scenario&)> get;
};

/// Every parameter, in the order of the docs.
const std::vector<Parameter>& registry();
/// nullptr when unknown.
const Parameter* find(const std::string& key);

/// Sets `key` from text (command line): parsed by kind, range-checked. ConfigError names `where`, the
/// key, the value and what was expected.
void set_from_text(Scenario& s, const std::string& key, const std::string& text, const std::string& where);

/// Checks what single values cannot: a DEM is given, rain ends after it starts, ...
void validate(const Scenario& s);

/// run.output_every_s as the run uses it: the value set, or for 0 the run's length over ten, at most 600 s.
double resolved_output_every_s(const Scenario& s);

/// The scenario as TOML with every parameter resolved (the "scenario as run").
std::string to_toml(const Scenario& s);
/// docs/scenario.md.
std::string markdown_reference();

}  // namespace rainflood::scenario
