// The peers' storm on a real DEM with the shallow-water engine, on either backend: the GPU machine's
// driver (it has no GDAL, so the DEM comes as an ESRI ASCII grid; scripts/device_shallow.sh makes and
// carries them). The same rain model, solver and engine loop as `rainflood run` (pipeline::
// make_shallow_engine), with the scenario's defaults; closed edges and nodata walls.
//
//   shallow_dem_run DEM.asc|--generate N [--backend cpu|cuda] [--rain-mm-h 50] [--rain-hours 1] [--end-hours 3]
//                   [--manning-n 0.035] [--rain-dt-s S] [--out FINAL_DEPTH.asc] [--every-s 600]
//
// --generate N: a synthetic catchment of N x N cells of 2 m instead of a file (hills, hollows and a
// gentle slope; the domain of at least 1e7 cells of issue 18 at N = 4096).
//
// Prints the particle count and the water balance every --every-s simulated seconds, then the wall
// time, the peak host memory and the final depth's wet area (> 5 cm); writes the final depth map.
//
// Under mpirun (`mpirun -np N shallow_dem_run ...`) the flow and the drops are split over the ranks, a
// rank per GPU with --backend cuda (docs/parallel.md); rank 0 prints, its own host memory, and writes.
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include "backends/backend.hpp"
#include "core/error.hpp"
#include "parallel/comm.hpp"
#include "pipeline/flow_engine.hpp"
#include "rain/rain_setup.hpp"
#include "scenario/scenario.hpp"
#include "validation/esri_ascii.hpp"

using namespace rainflood;

namespace {

struct Options {
  std::string dem, backend = "auto", out;
  int generate = 0;
  double rain_mm_h = 50, rain_hours = 1, end_hours = 3, manning_n = 0.035, rain_dt_s = -1, every_s = 600;
};

Options parse(int argc, char** argv) {
  Options o;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    auto value = [&]() -> std::string {
      if (k + 1 >= argc) throw ConfigError(a + ": expected a value after it");
      return argv[++k];
    };
    if (a == "--backend") o.backend = value();
    else if (a == "--rain-mm-h") o.rain_mm_h = std::stod(value());
    else if (a == "--rain-hours") o.rain_hours = std::stod(value());
    else if (a == "--end-hours") o.end_hours = std::stod(value());
    else if (a == "--manning-n") o.manning_n = std::stod(value());
    else if (a == "--rain-dt-s") o.rain_dt_s = std::stod(value());
    else if (a == "--every-s") o.every_s = std::stod(value());
    else if (a == "--out") o.out = value();
    else if (a == "--generate") o.generate = std::stoi(value());
    else if (!a.empty() && a[0] != '-' && o.dem.empty()) o.dem = a;
    else throw ConfigError("'" + a + "': expected DEM.asc or one of --backend --rain-mm-h --rain-hours --end-hours --manning-n "
                           "--rain-dt-s --every-s --out");
  }
  if (o.dem.empty() && o.generate <= 0) throw ConfigError("shallow_dem_run: expected DEM.asc (an ESRI ASCII grid in metres) or --generate N");
  return o;
}

terrain::Terrain terrain_of(const test_support::AsciiGrid& dem) {
  terrain::Terrain t;
  const int nx = dem.ncols, ny = dem.nrows;
  t.elevation = core::Grid<float>(nx, ny, 0.0f);
  t.valid = core::Grid<std::uint8_t>(nx, ny, 0);
  for (int r = 0; r < ny; ++r)
    for (int c = 0; c < nx; ++c) {
      if (dem.is_nodata(c, r)) continue;
      t.elevation.at(c, r) = static_cast<float>(dem.at(c, r));
      t.valid.at(c, r) = 1;
    }
  t.dx = t.dy = dem.cell;
  t.grid.nx = nx;
  t.grid.ny = ny;
  t.grid.gt = {dem.xll, dem.cell, 0.0, dem.yll + ny * dem.cell, 0.0, -dem.cell};
  return t;
}

void write_ascii(const std::string& path, const test_support::AsciiGrid& like, const core::Grid<float>& depth,
                 const terrain::Terrain& t) {
  const std::string tmp = path + ".partial";
  {
    std::ofstream f(tmp);
    f << "ncols " << like.ncols << "\nnrows " << like.nrows << "\nxllcorner " << like.xll << "\nyllcorner " << like.yll
      << "\ncellsize " << like.cell << "\nNODATA_value -9999\n";
    for (int r = 0; r < like.nrows; ++r) {
      for (int c = 0; c < like.ncols; ++c) f << (t.valid.at(c, r) ? depth.at(c, r) : -9999.0f) << (c + 1 < like.ncols ? ' ' : '\n');
    }
    if (!f) throw Error(path + ": could not write the final depth");
  }
  std::rename(tmp.c_str(), path.c_str());
}

/// N x N cells of 2 m: hills and hollows over a gentle slope (the grid's header only; values unused).
test_support::AsciiGrid generated(int n) {
  test_support::AsciiGrid g;
  g.ncols = g.nrows = n;
  g.cell = 2.0;
  g.values.resize(static_cast<std::size_t>(n) * n);
  const double pi2 = 6.283185307179586;
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      const double x = (c + 0.5) * g.cell, y = (n - r - 0.5) * g.cell;
      g.values[static_cast<std::size_t>(r) * n + c] = 50 + 6 * std::sin(pi2 * x / 1500) * std::sin(pi2 * y / 1100) +
                                                      3 * std::sin(pi2 * x / 410 + 1) * std::cos(pi2 * y / 530) + 0.004 * (x + y);
    }
  return g;
}

int run(const Options& o) {
  const test_support::AsciiGrid dem = o.generate > 0 ? generated(o.generate) : test_support::read_esri_ascii(o.dem);
  const terrain::Terrain t = terrain_of(dem);
  const scenario::Scenario sc;  // the defaults of `rainflood run`
  const backends::Backend backend = backends::parse_backend(o.backend);

  rain::Storm storm;
  storm.uniform = rain::Hyetograph::constant(o.rain_mm_h, 0.0, o.rain_hours * 3600.0);
  const rain::RainConfig rc = rain::config_of(sc);
  std::string rain_backend, flow_backend;
  // Over MPI ranks (`mpirun -np N shallow_dem_run ...`, a rank per GPU): each rank steps its share of
  // the drops and its strip of the flow, and rank 0 prints and writes.
  const std::shared_ptr<parallel::Comm> world = parallel::world();
  rain::RainSetup setup = rain::make_rain_setup(t, rc, rain::RainArea{});
  if (world->size() > 1) setup = rain::share_of_drops(setup, world->rank(), world->size());
  auto rain_model = backends::make_rain_model(backend, std::move(setup), storm, terrain::dry_surface(t), static_cast<float>(t.dx),
                                              static_cast<float>(t.dy), rain_backend);
  shallow::ShallowConfig c = shallow::config_of(sc);
  c.manning_n = o.manning_n;
  c.edges_open = false;  // the peers' scenario: closed edges and nodata
  c.nodata_open = false;
  auto solver = backends::make_shallow_solver(backend, t, c, flow_backend);
  auto engine = pipeline::make_shallow_engine(t, std::move(rain_model), std::move(solver), {}, world);
  if (world->rank() > 0 && !std::freopen("/dev/null", "w", stdout)) return 2;
  std::printf("dem %s: %d x %d cells of %.4g m; rain %s; flow %s; %s\n", o.generate > 0 ? "(generated)" : o.dem.c_str(), t.nx(), t.ny(), t.dx,
              rain_backend.c_str(), flow_backend.c_str(), world->describe().c_str());
  std::printf("storm %.4g mm/h for %.4g h, %.4g h simulated, n = %.4g, closed\n", o.rain_mm_h, o.rain_hours, o.end_hours, o.manning_n);

  const double end = o.end_hours * 3600.0, rain_dt = o.rain_dt_s > 0 ? o.rain_dt_s : sc.rain_dt_s;
  const auto t0 = std::chrono::steady_clock::now();
  auto wall = [&]() { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  double next_print = 0;
  long substeps = 0, particle_steps = 0;
  std::int64_t peak_particles = 0;
  while (engine->time() < end - 1e-9) {
    const double dt = engine->rain().max_step(std::min(rain_dt, end - engine->time()));
    const pipeline::CoupledStep s = engine->step(dt);
    substeps += s.sph_substeps;
    particle_steps += s.sph_substeps * engine->particle_count();
    peak_particles = std::max(peak_particles, engine->particle_count());
    if (engine->time() >= next_print - 1e-9) {
      const pipeline::WaterBalance b = engine->balance();
      std::printf("t %7.0f s | wall %8.2f s | %9lld particles | %8ld sub-steps | held %.6g m3 | balance error %.3g m3\n", engine->time(),
                  wall(), static_cast<long long>(engine->particle_count()), substeps, physics::to_m3(b.held), b.error_m3());
      std::fflush(stdout);
      next_print += o.every_s;
    }
  }
  const double seconds = wall();
  const core::Grid<float> depth = engine->depth_on_dem();
  double wet_m2 = 0, held_map = 0, deepest = 0;
  for (std::size_t k = 0; k < depth.size(); ++k) {
    if (!t.valid.data[k]) continue;
    held_map += depth.data[k] * t.dx * t.dy;
    deepest = std::max(deepest, static_cast<double>(depth.data[k]));
    if (depth.data[k] > 0.05) wet_m2 += t.dx * t.dy;
  }
  const pipeline::WaterBalance b = engine->balance();
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  std::printf("done: %.0f s simulated in %.2f s wall (%.1f x real time); %ld sub-steps, %.4g particle-steps (%.4g per s); peak %lld "
              "particles, %lld at the end\n",
              end, seconds, end / seconds, substeps, static_cast<double>(particle_steps), static_cast<double>(particle_steps) / seconds,
              static_cast<long long>(peak_particles), static_cast<long long>(engine->particle_count()));
  std::printf("water: held %.6g m3 (depth map %.6g m3), outflow %.6g m3, balance error %.3g m3; wet > 5 cm %.0f m2; deepest %.3f m; "
              "peak host RSS %.0f MiB\n",
              physics::to_m3(b.held), held_map, physics::to_m3(b.outflow), b.error_m3(), wet_m2, deepest, static_cast<double>(ru.ru_maxrss) / 1024.0);
  if (!o.out.empty() && world->rank() == 0) write_ascii(o.out, dem, depth, t);
  return b.closes() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  parallel::mpi_start(&argc, &argv);
  backends::use_gpu_of_this_rank();
  int rc = 2;
  try {
    rc = run(parse(argc, argv));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "shallow_dem_run: %s\n", e.what());
    if (parallel::world()->size() > 1) parallel::world()->abort_all("", 2);
  }
  parallel::mpi_stop();
  return rc;
}
