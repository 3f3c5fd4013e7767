#include "scenario/scenario.hpp"

#include <cmath>
#include <map>
#include <sstream>

#include "core/error.hpp"
#include "core/text.hpp"

namespace rainflood::scenario {
namespace {

/// A TOML basic string: quotes and backslashes escaped, control characters as \uXXXX.
std::string quoted(const std::string& s) {
  static const char* hex = "0123456789ABCDEF";
  std::string out = "\"";
  for (char c : s) {
    const auto b = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') out += '\\';
    if ((b < 0x20 && c != '\t') || b == 0x7F) {
      out += std::string("\\u00") + hex[b >> 4] + hex[b & 15];
      continue;
    }
    out += c;
  }
  return out + "\"";
}

std::string range_text(const Parameter& p) {
  if (p.kind == "choice") {
    std::string s;
    for (const auto& c : p.choices) s += (s.empty() ? "" : " | ") + c;
    return s;
  }
  if (p.kind != "number" && p.kind != "integer") return "";
  return (p.min_exclusive ? "> " : ">= ") + core::format_number(p.min) + " and <= " + core::format_number(p.max);
}

[[noreturn]] void bad(const std::string& where, const Parameter& p, const std::string& value, const std::string& expected) {
  throw ConfigError(where + ": " + p.key + " = " + value + ": expected " + expected + (p.unit.empty() ? "" : " [" + p.unit + "]"));
}

double as_number(const Parameter& p, const Value& v, const std::string& where) {
  double x = 0;
  if (const auto* d = std::get_if<double>(&v)) x = *d;
  else if (const auto* i = std::get_if<std::int64_t>(&v)) x = static_cast<double>(*i);
  else bad(where, p, std::holds_alternative<bool>(v) ? (std::get<bool>(v) ? "true" : "false") : quoted(std::get<std::string>(v)), "a number");
  const bool low_ok = p.min_exclusive ? x > p.min : x >= p.min;
  if (!std::isfinite(x) || !low_ok || x > p.max) bad(where, p, core::format_number(x), range_text(p));
  if (p.kind == "integer" && x != std::floor(x)) bad(where, p, core::format_number(x), "an integer");
  return x;
}

std::string as_text(const Parameter& p, const Value& v, const std::string& where) {
  const auto* s = std::get_if<std::string>(&v);
  if (!s) bad(where, p, "(not text)", p.kind == "choice" ? range_text(p) : "a quoted text");
  if (!core::is_plain_text(*s)) bad(where, p, quoted(*s), "UTF-8 text without line breaks or other control characters");
  if (p.kind == "choice") {
    for (const auto& c : p.choices)
      if (c == *s) return *s;
    bad(where, p, quoted(*s), range_text(p));
  }
  return *s;
}

template <class T>
Parameter number(std::string key, std::string unit, T Scenario::*member, double def, double min, double max, bool min_exclusive,
                 std::string help) {
  Parameter p;
  p.key = std::move(key);
  p.unit = std::move(unit);
  p.kind = std::is_same_v<T, double> ? "number" : "integer";
  p.def = core::format_number(def);
  p.min = min;
  p.max = max;
  p.min_exclusive = min_exclusive;
  p.help = std::move(help);
  p.set = [member, p](Scenario& s, const Value& v, const std::string& where) { s.*member = static_cast<T>(as_number(p, v, where)); };
  p.get = [member](const Scenario& s) { return core::format_number(static_cast<double>(s.*member)); };
  return p;
}

Parameter text(std::string key, std::string kind, std::string Scenario::*member, std::string def, std::vector<std::string> choices,
               std::string help) {
  Parameter p;
  p.key = std::move(key);
  p.kind = std::move(kind);
  p.def = std::move(def);
  p.choices = std::move(choices);
  p.help = std::move(help);
  p.set = [member, p](Scenario& s, const Value& v, const std::string& where) { s.*member = as_text(p, v, where); };
  p.get = [member](const Scenario& s) { return quoted(s.*member); };
  return p;
}

Parameter flag(std::string key, bool Scenario::*member, bool def, std::string help) {
  Parameter p;
  p.key = std::move(key);
  p.kind = "bool";
  p.def = def ? "true" : "false";
  p.help = std::move(help);
  p.set = [member, p](Scenario& s, const Value& v, const std::string& where) {
    const auto* b = std::get_if<bool>(&v);
    if (!b) bad(where, p, "(not a boolean)", "true or false");
    s.*member = *b;
  };
  p.get = [member](const Scenario& s) { return std::string(s.*member ? "true" : "false"); };
  return p;
}

std::vector<Parameter> build() {
  const double big = 1e12;
  std::vector<Parameter> r;
  r.push_back(text("dem.path", "file", &Scenario::dem, "", {}, "the DEM raster (GeoTIFF, COG, ESRI ASCII grid, VRT, ...)"));
  r.push_back(text("dem.crs", "text", &Scenario::crs, "", {}, "CRS for a DEM without one (EPSG:32633, PROJ string or WKT)"));
  r.push_back(text("run.out", "text", &Scenario::out, "rainflood_run", {}, "output folder (relative to the working directory)"));
  r.push_back(text("run.backend", "choice", &Scenario::backend, "auto", {"auto", "cpu", "cuda"}, "where rain and SPH run"));
  r.push_back(text("run.engine", "choice", &Scenario::engine, "shallow", {"shallow", "sph3d"},
                   "the flow engine: depth-integrated SPH for terrain at the DEM's resolution (shallow), or the paper's 3D SPH for splashes and local 3D detail (sph3d)"));
  r.push_back(number("run.end_hours", "h", &Scenario::end_hours, 2.0, 0, 720, true, "simulated time"));
  r.push_back(number("run.rain_dt_s", "s", &Scenario::rain_dt_s, 0.1, 0, 10, true, "rain step; the SPH sub-steps inside it as its stability demands"));
  r.push_back(number("run.output_every_s", "s", &Scenario::output_every_s, 0.0, 0, 1e7, false, "time between slices of flood.nc and rows of mass_balance.csv; 0 = the run's length over ten, at most 600 s"));
  r.push_back(number("run.memory_limit_gib", "GiB", &Scenario::memory_limit_gib, 0.0, 0, 1e6, false, "memory the run may use; 0 = what is available"));
  r.push_back(number("run.seed", "", &Scenario::seed, 1, 0, 4294967295.0, false, "random seed (drop velocities, birth positions)"));
  r.push_back(number("rain.intensity_mm_h", "mm/h", &Scenario::rain_mm_h, 50.0, 0, 500, false, "constant rain intensity"));
  r.push_back(number("rain.start_s", "s", &Scenario::rain_start_s, 0.0, 0, big, false, "start of the constant rain"));
  r.push_back(number("rain.hours", "h", &Scenario::rain_hours, 1.0, 0, 720, true, "duration of the constant rain"));
  r.push_back(text("rain.hyetograph", "file", &Scenario::hyetograph, "", {}, "CSV time_s,intensity_mm_h; replaces the constant rain"));
  r.push_back(text("rain.hyetograph_interpolation", "choice", &Scenario::hyetograph_interpolation, "step", {"step", "linear"}, "between hyetograph points"));
  r.push_back(text("rain.grid", "file", &Scenario::rain_grid, "", {}, "CF-NetCDF rain series (time, y, x) in mm/h"));
  r.push_back(text("rain.grid_variable", "text", &Scenario::rain_grid_variable, "rain", {}, "its variable"));
  r.push_back(text("rain.grid_list", "file", &Scenario::rain_grid_list, "", {}, "CSV start_s,end_s,file of GeoTIFFs in mm/h"));
  r.push_back(text("rain.area_mask", "file", &Scenario::area_mask, "", {}, "raster: rain falls where it is non-zero"));
  r.push_back(number("rain.drop_diameter_mm", "mm", &Scenario::drop_diameter_mm, 2.0, 0.1, 8, false, "sets the terminal fall speed (Atlas et al. 1973)"));
  r.push_back(number("rain.wind_east_m_s", "m/s", &Scenario::wind_east_m_s, 0.0, -60, 60, false, "wind towards the east"));
  r.push_back(number("rain.wind_north_m_s", "m/s", &Scenario::wind_north_m_s, 0.0, -60, 60, false, "wind towards the north"));
  r.push_back(number("rain.birth_height_m", "m", &Scenario::birth_height_m, 30.0, 0, 10000, true, "drops are born this far above the highest terrain"));
  r.push_back(number("rain.site_spacing_m", "m", &Scenario::site_spacing_m, 0.0, 0, 10000, false, "birth-site spacing; 0 = the DEM cell"));
  r.push_back(number("sph.spacing_m", "m", &Scenario::spacing_m, 0.0, 0, 100, false, "particle spacing s; 0 = half a DEM cell within [0.1, 1] m, coarsened to fit memory"));
  r.push_back(number("sph.support_factor", "", &Scenario::support_factor, 2.0, 1, 4, false, "support radius h = factor x s"));
  r.push_back(number("sph.expected_depth_m", "m", &Scenario::expected_depth_m, 1.0, 0, 1000, true, "deepest water expected: the speed of sound is >= 10 sqrt(2 g H)"));
  r.push_back(number("sph.expected_speed_m_s", "m/s", &Scenario::expected_speed_m_s, 3.0, 0, 100, false, "fastest flow expected: the speed of sound is >= 10 v"));
  r.push_back(number("sph.sound_speed_m_s", "m/s", &Scenario::sound_speed_m_s, 0.0, 0, 10000, false, "numerical speed of sound; 0 = from the two above"));
  r.push_back(number("sph.artificial_viscosity", "", &Scenario::artificial_viscosity, 0.05, 0, 1, false, "alpha: mu = 1e-3 + alpha rho h c / 8 [Pa s]"));
  r.push_back(flag("sph.surface_tension", &Scenario::surface_tension, false, "colour-field surface tension (paper Fig. 8)"));
  r.push_back(number("sph.sigma_n_m", "N/m", &Scenario::sigma_n_m, 0.0728, 0, 1000, false, "surface-tension coefficient"));
  r.push_back(number("sph.restitution", "", &Scenario::restitution, 0.2, 0, 1, false, "normal velocity kept after a bed reflection"));
  r.push_back(number("sph.manning_n", "s/m^(1/3)", &Scenario::manning_n, 0.03, 0, 1, false, "bed friction (both engines); 0 = frictionless"));
  r.push_back(text("sph.manning_raster", "file", &Scenario::manning_raster, "", {}, "raster of Manning's n per cell (roads, fields); its nodata cells take sph.manning_n"));
  r.push_back(number("sph.cfl", "", &Scenario::cfl, 0.4, 0, 1, true, "dt <= cfl h / (c + |v|max)"));
  r.push_back(text("sph.edges", "choice", &Scenario::edges, "open", {"open", "closed"}, "domain edges: outflow or walls (both engines)"));
  r.push_back(text("sph.nodata", "choice", &Scenario::nodata, "open", {"open", "closed"}, "nodata cells: outflow or walls (both engines)"));
  r.push_back(number("shallow.resolution_m", "m", &Scenario::sw_resolution_m, 0.0, 0, 1e5, false, "shallow engine: the particle spacing that splitting and merging keep; 0 = the DEM cell"));
  r.push_back(number("shallow.birth_depth_m", "m", &Scenario::sw_birth_depth_m, 0.001, 1e-6, 1, false, "shallow engine: a dry cell's rain becomes a particle at this depth over the cell"));
  r.push_back(number("shallow.cfl", "", &Scenario::sw_cfl, 0.3, 0.01, 1, false, "shallow engine: dt <= cfl h / (|u| + sqrt(g d))"));
  r.push_back(number("shallow.smoothing_ratio", "", &Scenario::sw_smoothing_ratio, 1.3, 1, 2.5, false, "shallow engine: h = ratio x sqrt(V / d) (about 20 neighbours at 1.3)"));
  r.push_back(number("shallow.viscosity_alpha", "", &Scenario::sw_viscosity_alpha, 1.0, 0, 5, false, "shallow engine: Monaghan's artificial viscosity (the stabilising term)"));
  r.push_back(flag("shallow.adaptive", &Scenario::sw_adaptive, false, "shallow engine: particle sizes follow the flow, coarse in deep slow water and fine at shores, fronts, films and walls, between resolution_m and coarsest_m (false: every particle at resolution_m); experimental"));
  r.push_back(number("shallow.coarsest_m", "m", &Scenario::sw_coarsest_m, 0.0, 0, 1e5, false, "shallow engine: the coarsest particle size of the adaptive resolution; 0 = 8 x resolution_m"));
  r.push_back(text("infiltration.model", "choice", &Scenario::infiltration_model, "none", {"none", "constant", "green_ampt"},
                   "loss to the soil (both engines): none, an initial loss and a constant rate, or Green-Ampt"));
  r.push_back(number("infiltration.initial_loss_mm", "mm", &Scenario::initial_loss_mm, 0.0, 0, 1e4, false, "constant: water the soil takes before the rate applies"));
  r.push_back(number("infiltration.rate_mm_h", "mm/h", &Scenario::loss_rate_mm_h, 0.0, 0, 1e4, false, "constant: the continuing loss rate"));
  r.push_back(number("infiltration.ks_mm_h", "mm/h", &Scenario::ks_mm_h, 10.0, 0, 1e4, false, "green_ampt: saturated hydraulic conductivity Ks"));
  r.push_back(number("infiltration.psi_mm", "mm", &Scenario::psi_mm, 110.0, 0, 1e5, false, "green_ampt: wetting-front suction head psi"));
  r.push_back(number("infiltration.dtheta", "", &Scenario::dtheta, 0.3, 0, 1, false, "green_ampt: moisture deficit (porosity less the initial water content)"));
  r.push_back(text("infiltration.initial_loss_raster", "file", &Scenario::initial_loss_raster, "", {}, "raster of the initial loss [mm] per cell; its nodata cells take the uniform value"));
  r.push_back(text("infiltration.rate_raster", "file", &Scenario::loss_rate_raster, "", {}, "raster of the loss rate [mm/h] per cell"));
  r.push_back(text("infiltration.ks_raster", "file", &Scenario::ks_raster, "", {}, "raster of Ks [mm/h] per cell"));
  r.push_back(text("infiltration.psi_raster", "file", &Scenario::psi_raster, "", {}, "raster of psi [mm] per cell"));
  r.push_back(text("infiltration.dtheta_raster", "file", &Scenario::dtheta_raster, "", {}, "raster of dtheta [-] per cell"));
  r.push_back(text("infiltration.landcover_raster", "file", &Scenario::landcover_raster, "", {}, "raster of integer land-cover or soil classes, mapped to parameters by infiltration.landcover_table"));
  r.push_back(text("infiltration.landcover_table", "file", &Scenario::landcover_table, "", {}, "CSV: class and the model's parameters (initial_loss_mm,rate_mm_h or ks_mm_h,psi_mm,dtheta), one row per class"));
  r.push_back(number("carpet.cells_per_dem_cell", "", &Scenario::carpet_cells_per_dem_cell, 4, 1, 16, false, "carpet cells per DEM cell side"));
  r.push_back(number("products.arrival_threshold_m", "m", &Scenario::arrival_threshold_m, 0.05, 0, 100, true, "arrival time and duration count depth above this"));
  r.push_back(number("products.wet_threshold_m", "m", &Scenario::wet_threshold_m, 0.005, 0, 100, false, "water-surface elevation is written where depth exceeds this"));
  return r;
}

}  // namespace

const std::vector<Parameter>& registry() {
  static const std::vector<Parameter> r = build();
  return r;
}

const Parameter* find(const std::string& key) {
  for (const auto& p : registry())
    if (p.key == key) return &p;
  return nullptr;
}

void set_from_text(Scenario& s, const std::string& key, const std::string& text, const std::string& where) {
  const Parameter* p = find(key);
  if (!p) throw ConfigError(where + ": unknown parameter '" + key + "' (rainflood scenario-doc lists them)");
  if (p->kind == "number" || p->kind == "integer") {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != text.size()) bad(where, *p, "'" + text + "'", "a number, " + range_text(*p));
    p->set(s, v, where);
  } else if (p->kind == "bool") {
    if (text != "true" && text != "false") bad(where, *p, "'" + text + "'", "true or false");
    p->set(s, text == "true", where);
  } else {
    p->set(s, text, where);
  }
}

void validate(const Scenario& s) {
  if (s.dem.empty()) throw ConfigError("scenario: dem.path is not set; expected a DEM file (--dem DEM or [dem] path = \"...\")");
  const int storms = !s.hyetograph.empty() + !s.rain_grid.empty() + !s.rain_grid_list.empty();
  if (storms > 1)
    throw ConfigError("scenario: rain.hyetograph, rain.grid and rain.grid_list exclude each other; " + std::to_string(storms) + " are set");
  if (s.output_every_s > 0 && s.output_every_s > s.end_hours * 3600.0)
    throw ConfigError("scenario: run.output_every_s = " + core::format_number(s.output_every_s) + " s is longer than the run (" +
                      core::format_number(s.end_hours * 3600.0) + " s); expected <= run.end_hours x 3600");
  if (s.landcover_raster.empty() != s.landcover_table.empty())
    throw ConfigError(std::string("scenario: infiltration.landcover_") + (s.landcover_raster.empty() ? "table" : "raster") +
                      " is set without infiltration.landcover_" + (s.landcover_raster.empty() ? "raster" : "table") + "; expected both or neither");
  for (const auto& f : s.inflows)
    if (f.hydrograph.empty()) throw ConfigError("scenario: inflow '" + f.name + "': hydrograph is not set; expected a CSV file");
}

double resolved_output_every_s(const Scenario& s) {
  if (s.output_every_s > 0) return s.output_every_s;
  return std::min(600.0, s.end_hours * 3600.0 / 10.0);
}

std::string to_toml(const Scenario& s) {
  std::ostringstream out;
  out << "# The scenario as run: every parameter resolved (rainflood scenario-doc explains each).\n";
  std::string section;
  for (const auto& p : registry()) {
    const std::string sec = p.key.substr(0, p.key.find('.'));
    if (sec != section) {
      out << "\n[" << sec << "]\n";
      section = sec;
    }
    out << p.key.substr(p.key.find('.') + 1) << " = " << p.get(s) << "\n";
  }
  for (const auto& f : s.inflows)
    out << "\n[[inflow]]\nname = " << quoted(f.name) << "\nx = " << core::format_number(f.x) << "\ny = " << core::format_number(f.y) << "\nx_end = " << core::format_number(f.x_end)
        << "\ny_end = " << core::format_number(f.y_end) << "\nhydrograph = " << quoted(f.hydrograph) << "\ninterpolation = " << quoted(f.interpolation)
        << "\n";
  return out.str();
}

std::string markdown_reference() {
  std::ostringstream out;
  out << "# Scenario parameters\n\n"
      << "Generated by `rainflood scenario-doc` from the one registry in `src/scenario/scenario.cpp`; a test\n"
      << "checks that this file matches it. A scenario is a TOML file with these sections; every key may also\n"
      << "be given on the command line as `--set section.key=value`, which overrides the file. The common ones\n"
      << "have short flags: `--dem`, `--out`, `--backend`, `--rain-mm-h`, `--rain-hours`, `--end-hours`.\n\n"
      << "| key | unit | default | allowed | meaning |\n| --- | --- | --- | --- | --- |\n";
  for (const auto& p : registry()) {
    std::string allowed = range_text(p);
    if (p.kind == "bool") allowed = "true, false";
    if (p.kind == "file") allowed = "a file path";
    if (p.kind == "text") allowed = "text";
    out << "| `" << p.key << "` | " << p.unit << " | `" << (p.def.empty() ? "\"\"" : p.def) << "` | " << allowed << " | " << p.help
        << " |\n";
  }
  out << "\nInflow sources are `[[inflow]]` tables: `name`, `x`, `y` (in the DEM's CRS), optional `x_end`, `y_end`\n"
      << "for a line source, `hydrograph` (CSV `time_s,discharge_m3_s`) and `interpolation` (`step` | `linear`).\n";
  return out.str();
}

}  // namespace rainflood::scenario
