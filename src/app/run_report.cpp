#include "app/run_report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <map>
#include <sstream>

#include "core/version.hpp"
#include "gis/atomic_file.hpp"
#include "gis/crs.hpp"
#include "report/html_report.hpp"
#include "report/palettes.hpp"
#include "report/qgis_style.hpp"
#include "report/quicklook.hpp"

namespace rainflood::app {
namespace {

namespace fs = std::filesystem;

std::pair<double, double> finite_range(const core::Grid<float>& g) {
  double lo = INFINITY, hi = -INFINITY;
  for (float v : g.data)
    if (std::isfinite(v)) {
      lo = std::min(lo, static_cast<double>(v));
      hi = std::max(hi, static_cast<double>(v));
    }
  return {lo, hi};
}

/// The mass-balance CSV as columns by name.
std::map<std::string, std::vector<double>> balance_columns(const std::string& header, const std::vector<std::string>& rows) {
  std::vector<std::string> names;
  std::stringstream hs(header);
  for (std::string n; std::getline(hs, n, ',');) names.push_back(n);
  std::map<std::string, std::vector<double>> cols;
  for (const auto& row : rows) {
    std::stringstream rs(row);
    std::size_t k = 0;
    for (std::string cell; std::getline(rs, cell, ',') && k < names.size(); ++k) {
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      cols[names[k]].push_back(end != cell.c_str() ? v : NAN);
    }
    for (; k < names.size(); ++k) cols[names[k]].push_back(NAN);  // rows of an older run lack the newer columns
  }
  return cols;
}

/// The q-quantile (0..1) of the values above `above`; NaN when there are none.
double quantile_above(const core::Grid<float>& g, double above, double q) {
  std::vector<float> v;
  for (float x : g.data)
    if (std::isfinite(x) && x > above) v.push_back(x);
  if (v.empty()) return NAN;
  const auto k = static_cast<std::size_t>(std::floor(q * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

std::string utc_now() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", &tm);
  return buf;
}

std::string duration_text(double s) {
  if (s < 120) return fmt::format("{:.0f} s", s);
  if (s < 7200) return fmt::format("{:.1f} min", s / 60);
  return fmt::format("{:.2f} h", s / 3600);
}

std::string storm_text(const scenario::Scenario& sc) {
  if (!sc.rain_grid.empty()) return "gridded rain from " + sc.rain_grid;
  if (!sc.rain_grid_list.empty()) return "gridded rain from the list " + sc.rain_grid_list;
  if (!sc.hyetograph.empty()) return "hyetograph " + sc.hyetograph;
  return fmt::format("{:g} mm/h for {:g} h from t = {:g} s", sc.rain_mm_h, sc.rain_hours, sc.rain_start_s);
}

}  // namespace

void write_product_style(const fs::path& tif, const core::Grid<float>& values, ProductStyle style, const std::string& unit) {
  report::RasterStyle s;
  s.unit = unit;
  const double hi = finite_range(values).second;
  const double top = report::nice_ceiling(std::isfinite(hi) ? hi : 1.0);
  switch (style) {
    case ProductStyle::Depth:
      s.ramp = report::depth_ramp();
      s.minimum = 0;
      s.maximum = top;
      s.transparent_at_or_below = 0;  // dry cells
      break;
    case ProductStyle::Speed:
      s.ramp = report::speed_ramp();
      s.minimum = 0;
      s.maximum = top;
      s.transparent_at_or_below = 0;
      break;
    case ProductStyle::Time:
      s.ramp = report::time_ramp();
      s.minimum = 0;
      s.maximum = top;
      break;
    case ProductStyle::Hazard:
      s.classes = report::hazard_classes();
      s.minimum = 0;
      s.transparent_at_or_below = 0;
      s.maximum = std::max(top, 2.0);
      break;
  }
  fs::path qml = tif;
  qml.replace_extension(".qml");
  gis::write_file_atomically(qml, report::qgis_raster_style(s));
}

fs::path write_run_report(const fs::path& out, const RunReportInput& in) {
  const terrain::Terrain& t = in.dem->terrain;
  const scenario::Scenario& sc = *in.scenario;
  const products::FloodMaps& maps = *in.maps;
  const nlohmann::json& j = in.summary;

  core::Grid<float> elevation = t.elevation;
  for (std::size_t c = 0; c < elevation.size(); ++c)
    if (!t.valid.data[c]) elevation.data[c] = NAN;
  const gis::CrsInfo crs = gis::describe_crs(t.grid.crs_wkt);
  report::MapFrame frame{&elevation, t.dx, t.dy, crs.epsg > 0 ? fmt::format("{} (EPSG:{})", crs.name, crs.epsg) : crs.name};
  const double threshold = sc.arrival_threshold_m;

  report::ReportPage page;
  std::vector<report::Picture>& pics = page.pictures;
  {
    // The ramp ends at the 99th percentile of the wet cells, so that a few deep pits do not wash out the rest.
    const double top = report::nice_ceiling(quantile_above(maps.max_depth, threshold, 0.99));
    report::QuicklookSpec spec{"Maximum water depth", "m", 1.0, threshold, report::scaled(report::depth_ramp(), 0, top), {}};
    pics.push_back({spec.title,
                    fmt::format("The largest depth each cell reached during the run, where it passed {:g} m, over a hillshade of the "
                                "DEM; deeper than {:g} m takes the darkest blue (the deepest: {:.2f} m).",
                                threshold, top, finite_range(maps.max_depth).second),
                    "max_depth.png", "max_depth.tif", report::render_quicklook(frame, maps.max_depth, spec).png});
  }
  {
    core::Grid<float> hazard = maps.hazard;
    for (std::size_t c = 0; c < hazard.size(); ++c)
      if (!(maps.max_depth.data[c] > threshold)) hazard.data[c] = NAN;
    report::QuicklookSpec spec{"Flood hazard rating", "m2/s", 1.0, 0.0, {}, report::hazard_classes()};
    pics.push_back({spec.title,
                    "The largest hazard rating HR = d (v + 0.5) [m2/s] of each cell, in the classes of Defra/EA FD2320 "
                    "(the debris factor is not included).",
                    "hazard.png", "hazard.tif", report::render_quicklook(frame, hazard, spec).png});
  }
  {
    const double top_min = report::nice_ceiling(std::max(1.0, finite_range(maps.arrival_time).second / 60.0));
    report::QuicklookSpec spec{"Arrival time", "min", 1.0 / 60.0, -1.0, report::scaled(report::time_ramp(), 0, top_min), {}};
    pics.push_back({spec.title,
                    fmt::format("When each cell's depth first passed {:g} m, in minutes since the run start; cells never that deep "
                                "show the hillshade only.",
                                threshold),
                    "arrival_time.png", "arrival_time.tif", report::render_quicklook(frame, maps.arrival_time, spec).png});
  }
  if (in.infiltration) {
    core::Grid<float> mm = *in.infiltration;
    for (float& f : mm.data) f *= 1000.0f;
    const double top = report::nice_ceiling(std::max(1.0, finite_range(mm).second));
    report::QuicklookSpec spec{"Cumulative infiltration", "mm", 1.0, 0.0, report::scaled(report::depth_ramp(), 0, top), {}};
    pics.push_back({spec.title,
                    fmt::format("The water each cell's soil took during the run [mm] ({}); the most: {:.1f} mm.",
                                sc.infiltration_model == "green_ampt" ? "Green-Ampt" : "initial loss and constant rate",
                                finite_range(mm).second),
                    "infiltration.png", "infiltration.tif", report::render_quicklook(frame, mm, spec).png});
  }
  for (const auto& p : pics)
    gis::write_file_atomically(out / p.png_file, std::string(p.png.begin(), p.png.end()));

  // Plots over time, from the mass balance rows.
  auto cols = balance_columns(in.balance_header, in.balance_rows);
  const std::vector<double>& time = cols["time_s"];
  auto sum = [&](const std::string& a, const std::string& b) {
    std::vector<double> s = cols[a];
    for (std::size_t k = 0; k < s.size() && k < cols[b].size(); ++k) s[k] += cols[b][k];
    return s;
  };
  page.plots.push_back({"Water balance", "volume [m3]", time,
                        {{"rain and inflow in", sum("rain_in_m3", "inflow_in_m3"), "#1f77b4"},
                         {"held on the ground", cols["water_held_m3"], "#2ca02c"},
                         {"out over the edges", cols["outflow_m3"], "#d62728"},
                         {"into the soil", cols["infiltrated_m3"], "#8c564b"},
                         {"waiting (counters, drops)", sum("counter_remainder_m3", "rain_in_flight_m3"), "#ff7f0e"}}});
  std::vector<double> wet_ha = cols["wet_area_m2"];
  for (double& v : wet_ha) v /= 1e4;
  page.plots.push_back({fmt::format("Wet area (depth above {:g} m)", threshold), "area [ha]", time, {{"wet area", wet_ha, "#1f77b4"}}});
  page.plots.push_back({"Largest depth", "depth [m]", time, {{"largest depth", cols["max_depth_m"], "#08306b"}}});

  const bool interrupted = j.value("interrupted", false);
  const bool closes = j.value("mass_balance_closes", false);
  const double sim = j.value("simulated_time_s", 0.0), wall = j.value("wall_time_s", 0.0);
  const auto& v = j["volume_m3"];
  page.title = "rainflood run: " + fs::path(sc.dem).filename().string();
  page.verdict_ok = closes && !interrupted;
  page.verdict = fmt::format("{} The mass balance {}: rain and inflow in {:.6g} m3 = held {:.6g} + out {:.6g} + waiting {:.6g} m3 "
                             "(error {:.3g} m3).",
                             interrupted ? fmt::format("Interrupted at {}; `rainflood run --resume {}` continues.", duration_text(sim),
                                                       out.string())
                                         : fmt::format("Finished: {} simulated in {} of wall time.", duration_text(sim),
                                                       duration_text(wall)),
                             closes ? "closes exactly" : "DOES NOT CLOSE", v.value("rain_in", 0.0) + v.value("inflow_in", 0.0),
                             v.value("water_held", 0.0), v.value("outflow", 0.0),
                             v.value("counter_remainder", 0.0) + v.value("rain_in_flight", 0.0), v.value("error", 0.0));
  const gis::DemInfo& info = in.dem->info;
  page.facts = {
      {"DEM", fmt::format("{} ({} x {} cells, {})", sc.dem, info.grid.nx, info.grid.ny, info.crs_name)},
      {"Simulation grid", fmt::format("{} x {} cells of {:.3g} x {:.3g} m, {}", t.nx(), t.ny(), t.dx, t.dy, frame.crs)},
      {"Storm", storm_text(sc)},
      {"Engine", fmt::format("{} (particle resolution {:.3g} m)", j.value("engine", std::string()), j.value("particle_spacing_m", 0.0))},
      {"Rain backend and device", j["backend"].value("rain", std::string())},
      {"Flow backend and device", j["backend"].value("flow", std::string())},
      {"Simulated time", duration_text(sim)},
      {"Wall time", fmt::format("{} ({:.1f} x real time)", duration_text(wall), wall > 0 ? sim / wall : 0.0)},
      {"Particles", fmt::format("{} at the end, {} born", j["particles"].value("now", 0), j["particles"].value("born", 0))},
      {"Largest depth", fmt::format("{:.3f} m", j.value("max_depth_m", 0.0))},
      {"Wet area at the end", fmt::format("{:.4g} ha (depth above {:g} m)", j.value("wet_area_m2", 0.0) / 1e4, threshold)},
      {"Depth map / particles volume", fmt::format("{:.4f}", j.value("depth_to_sph_volume_ratio", 0.0))},
      {"Program", core::version_line()},
      {"Report written", utc_now()}};
  page.scenario_toml = in.scenario_toml;
  for (const auto& [file, what] : in.products) page.products.push_back({file, what});
  for (const auto& p : pics) page.products.push_back({p.png_file, "quicklook of " + p.product_file});
  const fs::path report = out / "report.html";
  gis::write_file_atomically(report, report::render_html(page));
  return report;
}

}  // namespace rainflood::app
