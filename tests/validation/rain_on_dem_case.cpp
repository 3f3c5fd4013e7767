// Rain on a real DEM until the water comes to rest on a closed domain, against the fill-spill-merge
// equilibrium of the same water on the same DEM (fill_spill.cpp; Barnes et al. 2020). The DEM is an
// ESRI ASCII grid in metres (tests/validation/rain_on_dem/prepare_dems.sh makes them from
// ../shared/dems with GDAL, resampled to the cell size the run can afford; the GPU machine has no
// GDAL). The CLI's own test of the same comparison on the bundled sample valley runs in CI
// (rain_on_dem_test.cpp); this driver runs the shared DEMs on the GPU.
//
// Storm: uniform, --rain-mm-h for --rain-min minutes (default 100 mm/h for 30 min: 50 mm); closed
// edges and nodata walls; Manning n = 0.03 (the tool's default). The final depth is the particle
// volume per DEM cell (the water itself, not the carpet).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <memory>

#include "backends/backend.hpp"
#include "core/error.hpp"
#include "physics/sph_particle.hpp"
#include "pipeline/coupling.hpp"
#include "rain/rain_model.hpp"
#include "rain/rain_setup.hpp"
#include "sph/solver.hpp"
#include "validation/esri_ascii.hpp"
#include "validation/fill_spill.hpp"
#include "validation/validate_case.hpp"

namespace rainflood::validation {

namespace fs = std::filesystem;

namespace {

constexpr double k_wet_m = 0.05;  // wet: deeper than 5 cm, as the CLI's test counts it

}  // namespace

int rain_on_dem(const CaseOptions& o) {
  if (o.dem.empty()) throw Error("rain_on_dem: --dem FILE.asc is required (tests/validation/rain_on_dem/prepare_dems.sh makes them)");
  const test_support::AsciiGrid dem = test_support::read_esri_ascii(o.dem);
  const double s = spacing_of(o, 0.5, 0.5);
  const double rain_mm_h = o.rain_mm_h > 0 ? o.rain_mm_h : 100.0, rain_min = o.rain_min > 0 ? o.rain_min : 30.0;
  const double end_s = o.end_s > 0 ? o.end_s : 3600.0, record_every = 60.0;
  const int nx = dem.ncols, ny = dem.nrows;

  terrain::Terrain t;
  t.elevation = core::Grid<float>(nx, ny, 0.0f);
  t.valid = core::Grid<std::uint8_t>(nx, ny, 0);
  double z_lo = 1e30, z_hi = -1e30;
  for (int r = 0; r < ny; ++r)
    for (int c = 0; c < nx; ++c) {
      if (dem.is_nodata(c, r)) continue;
      t.elevation.at(c, r) = static_cast<float>(dem.at(c, r));
      t.valid.at(c, r) = 1;
      z_lo = std::min(z_lo, dem.at(c, r));
      z_hi = std::max(z_hi, dem.at(c, r));
    }
  t.dx = t.dy = dem.cell;
  t.grid.nx = nx;
  t.grid.ny = ny;
  t.grid.gt = {dem.xll, dem.cell, 0.0, dem.yll + ny * dem.cell, 0.0, -dem.cell};

  sph::SphConfig cfg;
  cfg.spacing_m = s;
  cfg.expected_depth_m = o.full ? 3.0 : 2.0;
  cfg.expected_speed_m_s = 4.0;
  cfg.manning_n = 0.03;
  cfg.edges_open = false;
  cfg.nodata_open = false;
  if (o.alpha >= 0) cfg.artificial_viscosity = o.alpha;
  const backends::Backend backend = backends::parse_backend(o.backend);
  std::string sph_backend, rain_backend;
  auto solver = backends::make_sph_solver(backend, t, cfg, sph_backend);
  rain::Storm storm;
  storm.uniform = rain::Hyetograph::constant(rain_mm_h, 0.0, rain_min * 60.0);
  rain::RainConfig rc;
  rc.birth_height_m = 10.0;
  rc.birth_jitter_m = 5.0;
  auto rain_model = backends::make_rain_model(backend, rain::make_rain_setup(t, rc, rain::RainArea{}), storm, terrain::dry_surface(t),
                                              static_cast<float>(t.dx), static_cast<float>(t.dy), rain_backend);
  pipeline::Coupling run(t, std::move(rain_model), std::move(solver), sph::InflowSet{}, 29);

  const std::size_t cells = static_cast<std::size_t>(nx) * ny;
  const double v = s * s * s, area = dem.cell * dem.cell;
  const double storm_depth_m = rain_mm_h / 1000.0 * rain_min / 60.0, particle_depth_m = v / area;
  if (storm_depth_m < 2 * particle_depth_m)
    std::fprintf(stderr, "rain_on_dem: warning: %.1f mm of rain make %.2f particles per cell (one = %.1f mm): most of it stays in the "
                 "cells' remainders; expected a finer --spacing\n", 1000 * storm_depth_m, storm_depth_m / particle_depth_m, 1000 * particle_depth_m);
  std::vector<double> depth(cells, 0.0), before(cells, 0.0);
  auto depth_now = [&]() {
    std::fill(depth.begin(), depth.end(), 0.0);
    const sph::ParticleBatch& p = run.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      const auto c = static_cast<std::ptrdiff_t>(std::floor(p.x[i] / dem.cell));
      const auto r = static_cast<std::ptrdiff_t>(std::floor(p.y[i] / dem.cell));
      if (c >= 0 && r >= 0 && c < nx && r < ny) depth[static_cast<std::size_t>(r * nx + c)] += v / area;
    }
    return fastest_speed(p);
  };
  std::ofstream series(fs::path(o.out) / "series.csv");
  series << "t_s,particles,max_speed_m_s,rain_m3,held_m3,balance_error_m3,depth_change_m\n";
  const auto t0 = std::chrono::steady_clock::now();
  double worst_balance = 0, change = 0;
  float vmax = 0;
  for (double when = record_every; when <= end_s + 1e-9; when += record_every) {
    while (run.time() < when - 1e-9) (void)run.step(run.rain()->max_step(std::min(0.1, when - run.time())));
    before = depth;
    vmax = depth_now();
    change = 0;
    for (std::size_t i = 0; i < cells; ++i) change += std::abs(depth[i] - before[i]);
    change /= static_cast<double>(cells);
    const pipeline::WaterBalance wb = run.balance();
    worst_balance = std::max(worst_balance, std::abs(wb.error_m3()));
    series << num(when) << "," << run.sph().particle_count() << "," << num(vmax) << "," << num(physics::to_m3(wb.rain_delivered)) << ","
           << num(physics::to_m3(wb.held)) << "," << num(wb.error_m3()) << "," << num(change) << "\n";
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "rain_on_dem: t = %.0f of %.0f s, %lld particles, fastest %.2f m/s, mean depth change %.4f m/min, wall %.0f s\n",
                 when, end_s, static_cast<long long>(run.sph().particle_count()), vmax, change, wall);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // The reference: the particles' water, spread as the uniform storm spread it, to its equilibrium.
  const pipeline::WaterBalance wb = run.balance();
  const double held = physics::to_m3(wb.held);
  core::Grid<float> zg(nx, ny);
  for (std::size_t c = 0; c < cells; ++c) zg.data[c] = t.valid.data[c] ? t.elevation.data[c] : std::nanf("");
  const core::Grid<float> water = spread_evenly(zg, held, area);
  // Scored: fill-spill-merge as published (D8). Beside it, the same on the bed the particles stand
  // on (bilinear; its diagonal saddles hold water that D8 drains): how much of the difference is
  // the bed's shape rather than the flow.
  const FillSpillResult ref = fill_spill_merge(zg, water, area);
  const FillSpillResult bed_ref = fill_spill_merge(zg, water, area, Connectivity::BilinearBed);
  const WetAgreement score = wet_agreement(depth, ref.depth, k_wet_m), bed_score = wet_agreement(depth, bed_ref.depth, k_wet_m);
  double map_volume = 0;
  std::vector<double> ref_depth(cells, 0.0), bed_ref_depth(cells, 0.0);
  for (std::size_t c = 0; c < cells; ++c) {
    if (!t.valid.data[c]) continue;
    ref_depth[c] = ref.depth.data[c];
    bed_ref_depth[c] = bed_ref.depth.data[c];
    map_volume += depth[c] * area;
  }
  write_esri_ascii(fs::path(o.out) / "final_depth.asc", dem, depth);
  write_esri_ascii(fs::path(o.out) / "reference_depth.asc", dem, ref_depth);
  write_esri_ascii(fs::path(o.out) / "bed_reference_depth.asc", dem, bed_ref_depth);
  write_meta(o.out, {{"case", "rain_on_dem"}, {"dem", fs::path(o.dem).filename().string()}, {"cells", std::to_string(std::count(t.valid.data.begin(), t.valid.data.end(), 1))},
                     {"cell_m", num(dem.cell)}, {"z_min_m", num(z_lo)}, {"z_max_m", num(z_hi)}, {"spacing_m", num(s)},
                     {"rain_mm_h", num(rain_mm_h)}, {"rain_min", num(rain_min)}, {"rain_m3", num(physics::to_m3(wb.rain_delivered))},
                     {"held_m3", num(held)}, {"remainder_m3", num(physics::to_m3(wb.matrix_remainder))},
                     {"in_flight_m3", num(physics::to_m3(wb.rain_in_flight))}, {"depth_map_m3", num(map_volume)}, {"reference_m3", num(ref.held_m3)},
                     {"reference_lakes", std::to_string(ref.lakes)}, {"wet_both", std::to_string(score.hits)},
                     {"wet_reference_only", std::to_string(score.misses)}, {"wet_rainflood_only", std::to_string(score.false_alarms)},
                     {"critical_success_index", num(score.csi)}, {"mean_level_error_m", num(score.level_error_m)},
                     {"bed_reference_lakes", std::to_string(bed_ref.lakes)}, {"bed_wet_both", std::to_string(bed_score.hits)},
                     {"bed_wet_reference_only", std::to_string(bed_score.misses)},
                     {"bed_wet_rainflood_only", std::to_string(bed_score.false_alarms)},
                     {"bed_critical_success_index", num(bed_score.csi)}, {"bed_mean_level_error_m", num(bed_score.level_error_m)},
                     {"depth_change_last_minute_m", num(change)}, {"max_speed_end_m_s", num(vmax)},
                     {"particles_end", std::to_string(run.sph().particle_count())}, {"balance_error_m3", num(worst_balance)},
                     {"backend", sph_backend}, {"rain_backend", rain_backend}, {"wall_s", num(wall)},
                     {"simulated_s", num(run.time())}});
  return 0;
}

}  // namespace rainflood::validation
