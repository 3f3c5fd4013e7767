// `rainflood run`: DEM, storm and scenario in; flood maps, a CF-NetCDF time series, the mass balance
// and a summary out (issue 5). The loop is pipeline::Coupling (rain, births, SPH) plus the carpet
// and the products; Ctrl-C / SIGTERM write what the run has and a checkpoint for --resume.
#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <filesystem>
#include <iostream>

#include "app/checkpoint.hpp"
#include "app/folder_lock.hpp"
#include "app/commands.hpp"
#include "app/dem_loading.hpp"
#include "app/progress.hpp"
#include "app/run_report.hpp"
#include "app/run_setup.hpp"
#include "app/scenario_file.hpp"
#include "app/signals.hpp"
#include "backends/backend.hpp"
#include "carpet/carpet.hpp"
#include "core/error.hpp"
#include "gis/atomic_file.hpp"
#include "gis/crs.hpp"
#include "gis/geotiff_writer.hpp"
#include "gis/netcdf_writer.hpp"
#include "gis/provenance.hpp"
#include "gis/roughness_reader.hpp"
#include "gis/soil_reader.hpp"
#include "gis/storm_reader.hpp"
#include "parallel/comm.hpp"
#include "pipeline/coupling.hpp"
#include "products/flood_products.hpp"
#include "scenario/scenario.hpp"
#include "sph/inflow.hpp"
#include "terrain/run_memory.hpp"

namespace rainflood::app {

void ensure_output_dir(const std::filesystem::path& dir);
rain::Storm build_storm(const RainArgs& a, const terrain::Terrain& terrain, const core::Grid<std::uint8_t>& rain_cells);
rain::RainArea rain_area_of(const std::string& mask_file, const terrain::Terrain& terrain);
core::Grid<std::uint8_t> rain_cells_of(const rain::RainArea& area, const terrain::Terrain& terrain);

namespace {

/// The fault the rank tests inject (docs/parallel.md): RAINFLOOD_FAULT_KILL_RANK_AT_S="R:T" makes rank R
/// kill itself with SIGKILL at the end of the first step that reaches simulated time T [s], after that
/// step's output and checkpoint, as a crashed node would; at a simulated time, so on any machine's speed.
struct KillFault {
  int rank = -1;
  double at_s = 0;
  [[nodiscard]] bool due(int r, double t) const { return rank >= 0 && r == rank && t >= at_s - 1e-9; }
};
KillFault kill_fault_from_env() {
  KillFault f;
  const char* text = std::getenv("RAINFLOOD_FAULT_KILL_RANK_AT_S");
  if (!text || !*text) return f;
  char rest = 0;
  if (std::sscanf(text, "%d:%lf%c", &f.rank, &f.at_s, &rest) != 2 || f.rank < 0 || !(f.at_s >= 0))
    throw ConfigError(fmt::format("RAINFLOOD_FAULT_KILL_RANK_AT_S = '{}': expected RANK:SECONDS, e.g. 1:120", text));
  return f;
}

namespace fs = std::filesystem;

constexpr const char* k_scenario_as_run = "scenario_as_run.toml";
constexpr const char* k_checkpoint = "checkpoint.bin";
constexpr const char* k_balance_header =
    "time_s,rain_in_m3,inflow_in_m3,water_held_m3,outflow_m3,counter_remainder_m3,error_m3,rain_in_flight_m3,"
    "rain_outside_m3,depth_volume_m3,depth_to_sph_volume_ratio,wet_area_m2,max_depth_m,infiltrated_m3";

/// The bytes of a file that build_scenario has read already.
std::string read_text_file(const fs::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ConfigError("--resume: cannot read '" + path.string() + "'");
  return std::string((std::istreambuf_iterator<char>(f)), {});
}

scenario::Scenario build_scenario(const RunArgs& a) {
  scenario::Scenario s;
  if (!a.resume_dir.empty()) {
    read_scenario_file(fs::path(a.resume_dir) / k_scenario_as_run, s);
    if (!a.scenario_file.empty() || !a.set.empty() || !a.flags.empty())
      throw ConfigError("--resume: a resumed run takes its scenario from " + (fs::path(a.resume_dir) / k_scenario_as_run).string() +
                        "; expected no scenario file, --set or flags beside --resume");
    s.out = a.resume_dir;
    return s;
  }
  if (!a.scenario_file.empty()) read_scenario_file(a.scenario_file, s);
  // A file named on the command line is taken from the folder the command runs in; it is kept absolute,
  // as a scenario file's are, so that scenario_as_run.toml (and --resume) finds it from any folder.
  auto set = [&](const std::string& key, const std::string& text, const std::string& where) {
    const scenario::Parameter* p = scenario::find(key);
    const bool file = p && p->kind == "file" && !text.empty() && fs::exists(text);  // not a GDAL "NETCDF:..." name
    scenario::set_from_text(s, key, file ? fs::absolute(text).lexically_normal().string() : text, where);
  };
  for (const auto& [key, text] : a.flags) set(key, text, "--" + key);
  for (const auto& kv : a.set) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) throw ConfigError("--set '" + kv + "': expected section.key=value");
    set(kv.substr(0, eq), kv.substr(eq + 1), "--set");
  }
  scenario::validate(s);
  s.output_every_fitted = s.output_every_s <= 0;
  if (s.output_every_fitted) s.output_every_s = scenario::resolved_output_every_s(s);
  return s;
}

RainArgs rain_args_of(const scenario::Scenario& s) {
  RainArgs r;
  r.rain_mm_h = s.rain_mm_h;
  r.rain_start_s = s.rain_start_s;
  r.rain_hours = s.rain_hours;
  r.hyetograph = s.hyetograph;
  r.hyetograph_interp = s.hyetograph_interpolation;
  r.rain_grid = s.rain_grid;
  r.rain_grid_variable = s.rain_grid_variable;
  r.rain_grid_list = s.rain_grid_list;
  return r;
}

sph::SphConfig sph_config_of(const scenario::Scenario& s, const terrain::Terrain& t, double budget_bytes) {
  sph::SphConfig c;
  if (s.spacing_m > 0) {
    c.spacing_m = s.spacing_m;
  } else {
    // Half a DEM cell within [0.1, 1] m, but no coarser than a quarter of the deepest water expected (the
    // depth resolution is about s), then coarsened until the run fits the memory budget.
    const double start = std::min(terrain::default_particle_spacing(std::sqrt(t.dx * t.dy)), std::max(0.05, 0.25 * s.expected_depth_m));
    c.spacing_m = terrain::particle_spacing_within_budget(t.nx(), t.ny(), t.dx, t.dy, budget_bytes, {}, start);
  }
  c.support_factor = s.support_factor;
  c.expected_depth_m = s.expected_depth_m;
  c.expected_speed_m_s = s.expected_speed_m_s;
  c.sound_speed_m_s = s.sound_speed_m_s;
  c.artificial_viscosity = s.artificial_viscosity;
  c.surface_tension = s.surface_tension;
  c.sigma_n_m = s.sigma_n_m;
  c.restitution = s.restitution;
  c.manning_n = s.manning_n;
  c.cfl = s.cfl;
  c.edges_open = s.edges == "open";
  c.nodata_open = s.nodata == "open";
  c.seed = static_cast<std::uint64_t>(s.seed);
  return c;
}

std::vector<sph::InflowSource> inflows_of(const scenario::Scenario& s, const terrain::Terrain& t) {
  std::vector<sph::InflowSource> out;
  const auto& gt = t.grid.gt;
  for (const auto& e : s.inflows) {
    sph::InflowSource src;
    src.name = e.name;
    // CRS coordinates of the simulation grid -> local metres (x east of the west edge, y south of the north edge).
    auto local = [&](double X, double Y, double& x, double& y) {
      x = (X - gt[0]) / gt[1] * t.dx;
      y = (Y - gt[3]) / gt[5] * t.dy;
      if (x < 0 || y < 0 || x >= t.width() || y >= t.height())
        throw ConfigError(fmt::format("inflow '{}': ({}, {}) lies outside the DEM; expected a point inside it, in the DEM's CRS",
                                      e.name, X, Y));
    };
    local(e.x, e.y, src.x0, src.y0);
    local(e.x_end, e.y_end, src.x1, src.y1);
    src.hydrograph = sph::read_hydrograph_csv(e.hydrograph,
                                              e.interpolation == "step" ? rain::Interpolation::Step : rain::Interpolation::Linear,
                                              "inflow '" + e.name + "'");
    out.push_back(std::move(src));
  }
  return out;
}

/// One mass_balance.csv row; wet_area [m2] and max_depth [m] are those of the depth map at time t.
std::string balance_row(double t, const pipeline::WaterBalance& b, double depth_volume, double ratio, double wet_area,
                        double max_depth) {
  return fmt::format("{:.3f},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.3g},{:.9g},{:.9g},{:.9g},{:.6g},{:.9g},{:.6g},{:.9g}", t,
                     physics::to_m3(b.rain_delivered),
                     physics::to_m3(b.inflow_delivered), physics::to_m3(b.held), physics::to_m3(b.outflow),
                     physics::to_m3(b.matrix_remainder + b.inflow_remainder), b.error_m3(), physics::to_m3(b.rain_in_flight),
                     physics::to_m3(b.rain_outside), depth_volume, ratio, wet_area, max_depth, physics::to_m3(b.infiltrated));
}

/// The paper's 3D SPH (run.engine = "sph3d"): solver, memory check, carpet, coupling and hand-off.
void set_up_sph3d(RunSetup& setup, backends::Backend backend, std::unique_ptr<rain::RainModel> rain_model, double budget,
                  double rain_water_m3, double storm_depth_m) {
  const scenario::Scenario& sc = setup.scenario;
  const terrain::Terrain& terrain = setup.dem->terrain;
  // SPH, on the same backend choice.
  const sph::SphConfig sph_cfg = sph_config_of(sc, terrain, budget);
  std::string& sph_backend = setup.flow_backend;
  auto solver = backends::make_sph_solver(backend, terrain, sph_cfg, sph_backend);
  const sph::SphRun& sph_run = solver->run();
  std::vector<sph::InflowSource> inflow_sources = inflows_of(sc, terrain);
  // Will the water fit? The storm's whole volume (and the inflows') as particles, before the run starts.
  {
    double water_m3 = rain_water_m3;
    for (const auto& f : inflow_sources) water_m3 += f.hydrograph.cumulative_volume_m3(1e30);
    const terrain::RunMemoryModel model;
    const double particles = water_m3 / physics::to_m3(sph_run.particle_volume);
    const bool on_gpu = sph_backend.rfind("cuda", 0) == 0 || sph_backend.find(": cuda") != std::string::npos;
    const double per = on_gpu ? model.device_bytes_per_particle : model.bytes_per_particle;
    const auto estimate = terrain::estimate_run_memory(terrain.nx(), terrain.ny(), terrain.dx, terrain.dy, model, sph_run.spacing_m);
    const double grids = estimate.bytes - static_cast<double>(estimate.particles) * model.bytes_per_particle;  // all but particles
    const double have = on_gpu ? static_cast<double>(backends::gpu_status().device_memory_bytes) : budget;
    const double need = particles * per + (on_gpu ? 0.0 : grids);
    if (have > 0 && need > have)
      throw ConfigError(fmt::format("sph.spacing_m = {} m: the storm's {:.4g} m3 of water make {:.3g} particles needing {} of {} memory, "
                                    "and {} is available; expected a coarser spacing (at least {:.3g} m) or a smaller storm",
                                    sph_run.spacing_m, water_m3, particles, human_bytes(need), on_gpu ? "device" : "host",
                                    human_bytes(have), sph_run.spacing_m * std::cbrt(need / have)));
    std::cerr << fmt::format("rainflood: up to {:.3g} particles for {:.4g} m3 of water: about {} ({:.3g} particles per GiB)\n",
                             particles, water_m3, human_bytes(particles * per), terrain::particles_per_gib(per));
  }
  carpet::CarpetConfig carpet_cfg;
  carpet_cfg.cells_per_dem_cell = static_cast<int>(sc.carpet_cells_per_dem_cell);
  auto carpet = backends::make_carpet(backend, terrain, carpet_cfg, sph_run.spacing_m);
  auto coupling = std::make_unique<pipeline::Coupling>(terrain, std::move(rain_model), std::move(solver),
                                                       sph::InflowSet(std::move(inflow_sources), sph_run.particle_volume),
                                                       static_cast<std::uint64_t>(sc.seed));
  coupling->set_carpet(carpet.get());
  coupling->set_hand_off(backends::make_hand_off(terrain, coupling->rain(), coupling->sph(), carpet.get()));
  if (storm_depth_m > 0) {
    const double particle_depth = physics::to_m3(sph_run.particle_volume) / (terrain.dx * terrain.dy);
    if (storm_depth_m < particle_depth)
      std::cerr << fmt::format("rainflood: warning: the storm's {:.1f} mm make less than one particle per DEM cell (one particle = "
                               "{:.1f} mm over a cell): a cell's rain stays in its remainder, outside the flow and the depth maps, "
                               "until it makes a whole particle. A smaller sph.spacing_m, or run.engine = \"shallow\", resolves it\n",
                               1000 * storm_depth_m, 1000 * particle_depth);
  }
  std::cerr << "rainflood: carpet " << carpet->backend_name() << "\n";
  setup.engine = pipeline::make_sph3d_engine(std::move(coupling), std::move(carpet), terrain);
}

/// The shallow-water engine (run.engine = "shallow", the default): the solver on the chosen backend,
/// memory check, inflows as mass.
void set_up_shallow(RunSetup& setup, backends::Backend backend, std::unique_ptr<rain::RainModel> rain_model, double budget) {
  const scenario::Scenario& sc = setup.scenario;
  const terrain::Terrain& terrain = setup.dem->terrain;
  const shallow::ShallowConfig c = shallow::config_of(sc);
  const shallow::MemoryEstimate need = shallow::estimate_memory(terrain.nx(), terrain.ny(), terrain.dx, terrain.dy, c.resolution_m);
  if (need.bytes > budget)
    throw ConfigError(fmt::format("shallow.resolution_m = {} m: up to {:.3g} particles (every cell wet) need {} of host memory and {} "
                                  "is available; expected a coarser resolution (at least {:.3g} m) or run.memory_limit_gib",
                                  need.resolution_m, need.particles, human_bytes(need.bytes), human_bytes(budget),
                                  need.resolution_m * std::sqrt(need.bytes / budget)));
  setup.notes.push_back(fmt::format("up to {:.3g} particles (every cell wet at {:.3g} m): about {}", need.particles, need.resolution_m,
                                    human_bytes(need.bytes)));
  auto solver = backends::make_shallow_solver(backend, terrain, c, setup.flow_backend);
  setup.engine = pipeline::make_shallow_engine(terrain, std::move(rain_model), std::move(solver), inflows_of(sc, terrain),
                                               parallel::world());
}

}  // namespace

RunSetup set_up_run(const RunArgs& args) {
  RunSetup setup;
  setup.scenario = build_scenario(args);
  const scenario::Scenario& sc = setup.scenario;
  const int ranks = parallel::world()->size();
  if (ranks > 1 && sc.engine != "shallow")
    throw ConfigError(fmt::format("run.engine = \"{}\" runs on one rank and mpirun started {}; expected run.engine = \"shallow\" "
                                  "(the engine split over ranks) or one rank",
                                  sc.engine, ranks));
  const backends::Backend backend = backends::parse_backend(sc.backend, "run.backend");
  DemArgs dem_args{sc.dem, sc.crs, sc.memory_limit_gib > 0 ? std::optional<double>(sc.memory_limit_gib) : std::nullopt, sc.engine,
                    sc.sw_resolution_m};
  setup.dem = std::make_unique<gis::Dem>(load_dem(dem_args));
  if (setup.dem->transfer.warped())
    std::cerr << fmt::format("rainflood: the DEM's CRS is geographic: simulated on EPSG:{}, {} x {} cells of {:.4g} m; the products go back "
                             "to the DEM's own grid\n",
                             setup.dem->metric_epsg, setup.dem->terrain.nx(), setup.dem->terrain.ny(), setup.dem->terrain.dx);
  if (!sc.manning_raster.empty())
    setup.dem->terrain.manning_n = gis::read_manning_raster(sc.manning_raster, setup.dem->terrain, sc.manning_n);
  const terrain::Terrain& terrain = setup.dem->terrain;
  // The soil (infiltration.*), read before anything else is set up: a bad raster or table stops the run here.
  const soil::SoilSettings soil_settings = soil::settings_of(sc);
  soil::Soil soil;
  if (soil_settings.model != soil::LossModel::None)
    soil = soil::Soil(gis::read_soil(soil_settings, terrain), terrain.valid, terrain.dx * terrain.dy);

  // Rain.
  const rain::RainArea area = rain_area_of(sc.area_mask, terrain);
  rain::Storm storm = build_storm(rain_args_of(sc), terrain, rain_cells_of(area, terrain));
  // The storm's whole volume [m3], for the memory check below.
  double storm_m3 = 0;
  for (const auto& f : storm.frames)
    for (float v : f.intensity_m_s.data)
      if (std::isfinite(v)) storm_m3 += static_cast<double>(v) * (f.end_s - f.start_s) * terrain.dx * terrain.dy;
  const double storm_depth_m = storm.gridded() ? 0.0 : storm.uniform.cumulative_depth_m(1e30);
  const rain::RainConfig rc = rain::config_of(sc);
  std::string& rain_backend = setup.rain_backend;
  rain::RainSetup rain_setup = rain::make_rain_setup(terrain, rc, area);
  const double rain_area_m2 = rain_setup.rain_area_m2();
  // Over ranks each rank steps its share of the drops (the shallow engine merges their hits).
  if (ranks > 1) rain_setup = rain::share_of_drops(rain_setup, parallel::world()->rank(), ranks);
  auto rain_model = backends::make_rain_model(backend, std::move(rain_setup), std::move(storm), terrain::dry_surface(terrain),
                                              static_cast<float>(terrain.dx), static_cast<float>(terrain.dy), rain_backend);
  const double budget = sc.memory_limit_gib > 0 ? sc.memory_limit_gib * 1073741824.0
                                                : 0.8 * static_cast<double>(terrain::available_memory_bytes());
  if (sc.engine == "shallow") {
    set_up_shallow(setup, backend, std::move(rain_model), budget > 0 ? budget : 8e9);
  } else {
    set_up_sph3d(setup, backend, std::move(rain_model), budget > 0 ? budget : 8e9, storm_m3 + storm_depth_m * rain_area_m2,
                 storm_depth_m);
  }
  if (sc.output_every_fitted)
    std::cerr << fmt::format("rainflood: run.output_every_s not set: writing every {:g} s (the run's length over ten, at most 600 s)\n",
                             sc.output_every_s);
  if (soil.active()) {
    setup.notes.push_back(soil.describe());
    setup.engine->set_soil(std::move(soil));
  }
  for (const auto& note : setup.notes) std::cerr << "rainflood: " << note << "\n";
  std::cerr << "rainflood: rain backend " << rain_backend << "; " << setup.engine->name() << " flow backend " << setup.flow_backend
            << "\n";
  std::cerr << "rainflood: " << setup.engine->describe() << "\n";
  return setup;
}

int run_flood(const RunArgs& args, const std::string& command_line) {
  const bool resuming = !args.resume_dir.empty();
  RunSetup setup = set_up_run(args);
  const scenario::Scenario& sc = setup.scenario;
  const gis::Dem& dem = *setup.dem;
  const terrain::Terrain& terrain = dem.terrain;
  const fs::path out(sc.out);
  pipeline::FlowEngine& run = *setup.engine;
  const std::string& rain_backend = setup.rain_backend;
  const std::string& flow_backend = setup.flow_backend;
  products::FloodMaps maps(terrain, sc.arrival_threshold_m);
  // Over MPI ranks every rank steps its strip and computes the same maps; rank 0 alone writes files.
  const std::shared_ptr<parallel::Comm> world = parallel::world();
  const bool writer = world->rank() == 0;
  std::unique_ptr<FolderLock> lock;  // one live run a folder (rank 0 holds it for all)
  if (writer) {
    ensure_output_dir(out);
    lock = std::make_unique<FolderLock>(out);
  }

  // Outputs: flood.nc on the input's own grid; the scenario as run.
  const std::string history = gis::provenance_line(command_line);
  const std::vector<gis::NetcdfVariable> nc_vars = {
      {"depth", "water depth", "m", "sea_floor_depth_below_sea_surface", true},
      {"wse", "water surface elevation", "m", "sea_surface_height_above_geoid", true},
      {"speed", "depth-averaged flow speed", "m s-1", "", true},
      {"infiltration", "cumulative infiltration into the soil", "m", "", true},
      {"elevation", "terrain elevation", "m", "surface_altitude", false}};
  gis::NetcdfOptions nc_opt;
  nc_opt.run_start_iso8601 = "1970-01-01T00:00:00Z";
  nc_opt.history = history;
  Checkpoint resume;
  const double output_every = scenario::resolved_output_every_s(sc);
  double next_output = output_every;
  double last_sample = 0;
  double last_slice = 0;
  std::vector<std::string> rows;
  double wall_before = 0;
  std::unique_ptr<gis::NetcdfSeriesWriter> nc;  // rank 0's
  std::size_t slices = 0;                       // in flood.nc
  // What the checkpoints belong to: this DEM, and the scenario_as_run.toml of this folder as written.
  CheckpointOwner owner;
  owner.dem_crc = terrain_crc(terrain);
  const std::string scenario_text = resuming ? read_text_file(out / k_scenario_as_run) : scenario::to_toml(sc);
  owner.scenario_crc = crc32_of(scenario_text.data(), scenario_text.size());
  if (resuming) {
    resume = read_checkpoint(out / k_checkpoint, owner);
    run.restore_state(resume.engine);
    maps.restore_state(resume.maps);
    next_output = resume.next_output_s;
    last_sample = resume.last_sample_s;
    last_slice = resume.last_slice_s;
    rows = resume.balance_rows;
    wall_before = resume.wall_s;
    slices = resume.slices;
    if (writer)
      nc = std::make_unique<gis::NetcdfSeriesWriter>(out / "flood.nc", dem.info.grid, nc_vars, nc_opt, resume.slices,
                                                     resume.last_slice_s);
    std::cerr << fmt::format("rainflood: resuming {} at t = {:.1f} s\n", out.string(), run.time());
  } else if (writer) {
    nc = std::make_unique<gis::NetcdfSeriesWriter>(out / "flood.nc", dem.info.grid, nc_vars, nc_opt);
    nc->write_static("elevation", dem.elevation_on_input);
    gis::write_file_atomically(out / k_scenario_as_run, scenario_text);
  }

  auto to_input = [&](const core::Grid<float>& g) { return dem.transfer.to_input(g, gis::Resampling::Bilinear); };
  double ratio = 1.0;
  auto current_state = [&]() {
    return products::water_state(terrain, run.depth_on_dem(), run.speed_on_dem(), sc.wet_threshold_m);
  };
  auto write_output = [&](double t, const products::WaterState& st) {
    if (writer) {
      const auto d = to_input(st.depth), w = to_input(st.wse), v = to_input(st.speed), f = to_input(run.infiltration_on_dem());
      nc->append(t, {&d, &w, &v, &f});
    }
    ++slices;
    last_slice = t;
    const pipeline::WaterBalance b = run.balance();
    const double depth_volume = products::volume_under(terrain, st.depth);
    const double held = physics::to_m3(b.held);
    ratio = held > 0 ? depth_volume / held : (depth_volume > 0 ? INFINITY : 1.0);
    // The shallow engine's depth map holds the particles' volume by construction (2 % allowed); the 3D
    // engine's carpet resolves depth to about the particle spacing (10 %).
    const double allowed = run.name() == "shallow" ? 0.02 : 0.1;
    if (writer && held > 0 && std::fabs(ratio - 1.0) > allowed)
      std::cerr << fmt::format("\nrainflood: warning: at t = {:.0f} s the volume under the depth map ({:.4g} m3) is {:.3f} x the "
                               "particles' water ({:.4g} m3); expected {:.2f}..{:.2f} (the depth resolution is about {:.2f} m)\n",
                               t, depth_volume, ratio, held, 1 - allowed, 1 + allowed, run.resolution_m());
    rows.push_back(balance_row(t, b, depth_volume, ratio, products::wet_area(terrain, st.depth, sc.arrival_threshold_m),
                               products::largest_depth(terrain, st.depth)));
    if (!writer) return;
    std::string csv = std::string(k_balance_header) + "\n";
    for (const auto& r : rows) csv += r + "\n";
    gis::write_file_atomically(out / "mass_balance.csv", csv);
  };
  auto checkpoint = [&](double wall_now) {
    Checkpoint c;
    c.owner = owner;
    c.engine = run.save_state();  // every rank's particles, gathered (collective)
    if (!writer) return;
    c.maps = maps.save_state();
    c.next_output_s = next_output;
    c.last_sample_s = last_sample;
    c.slices = slices;
    c.last_slice_s = last_slice;
    c.balance_rows = rows;
    c.wall_s = wall_now;
    write_checkpoint(out / k_checkpoint, c);
  };

  install_stop_handlers();
  const double end = sc.end_hours * 3600.0;
  Progress progress(end);
  // Over ranks the balance is collective, and the progress line comes on each rank's own wall-clock
  // schedule: it shows the balance of the last step that sampled the maps, taken by all ranks together.
  const bool ranked = world->size() > 1;
  pipeline::WaterBalance shown;
  double flow_step_s = 0;  // [s] the flow's last sub-step, the stable step of its fastest particle
  auto counts = [&]() {
    const pipeline::WaterBalance b = ranked ? shown : run.balance();
    return fmt::format("{} particles | flow step {:.3g} s | water {:.4g} m3 | balance error {:.2g} m3", run.particle_count(),
                       flow_step_s, physics::to_m3(b.held), b.error_m3());
  };
  // A signal reaches the ranks at different steps: they stop together, at the first step any saw it.
  // --stop-at-s stops at the end of the first step that reaches it, without shortening a step, so that a
  // resumed run takes the uninterrupted run's steps.
  const bool stop_at_given = args.stop_at_s >= 0;
  auto stop_now = [&]() {
    const bool at_time = stop_at_given && run.time() >= args.stop_at_s - 1e-9 && run.time() < end - 1e-9;
    return world->any(stop_requested() || at_time);
  };
  const KillFault fault = kill_fault_from_env();
  bool stopping = false;
  while (run.time() < end - 1e-9 && !(stopping = stop_now())) {
    const double dt = run.rain().max_step(std::min({sc.rain_dt_s, next_output - run.time(), end - run.time()}));
    const pipeline::CoupledStep step = run.step(dt);
    if (step.sph_substeps > 0) flow_step_s = step.sph_dt;
    const bool output_due = run.time() >= next_output - 1e-9;
    if (step.sph_substeps > 0 || output_due) {
      const products::WaterState state = current_state();  // once per step, for the maps and the output
      if (ranked) shown = run.balance();
      if (step.sph_substeps > 0) {
        maps.sample(state, run.time(), run.time() - last_sample);
        last_sample = run.time();
      }
      if (output_due) {
        write_output(run.time(), state);
        next_output += output_every;
        checkpoint(wall_before + progress.wall_seconds());
      }
    }
    if (fault.due(world->rank(), run.time())) ::raise(SIGKILL);
    progress.update(run.time(), counts);
  }
  progress.update(run.time(), counts, true);
  progress.finish();
  const bool interrupted = stopping;
  if (interrupted) checkpoint(wall_before + progress.wall_seconds());
  else if (slices == 0 || run.time() > last_slice + 1e-9) write_output(run.time(), current_state());
  const pipeline::WaterBalance b = run.balance();  // collective over ranks
  if (!writer) return interrupted ? 130 : 0;  // the rest reads no other rank and writes files

  const core::Grid<float> infiltration = run.infiltration_on_dem();
  // The maps, as COGs on the input's own grid, each with a QGIS style beside it (QGIS loads "<name>.qml" with "<name>.tif").
  struct Cog {
    const char* file;
    const core::Grid<float>* grid;
    const char* what;
    const char* unit;
    ProductStyle style;
  };
  const std::vector<Cog> cogs = {
      {"max_depth.tif", &maps.max_depth, "maximum water depth", "m", ProductStyle::Depth},
      {"max_speed.tif", &maps.max_speed, "maximum flow speed", "m s-1", ProductStyle::Speed},
      {"time_of_max_depth.tif", &maps.time_of_max_depth, "time of maximum depth since the run start", "s", ProductStyle::Time},
      {"arrival_time.tif", &maps.arrival_time, "first time depth exceeded the arrival threshold", "s", ProductStyle::Time},
      {"duration.tif", &maps.duration, "time with depth above the arrival threshold", "s", ProductStyle::Time},
      {"hazard.tif", &maps.hazard, "maximum hazard rating d (v + 0.5)", "m2 s-1", ProductStyle::Hazard},
      {"final_depth.tif", &maps.final_depth, "water depth at the end of the run", "m", ProductStyle::Depth},
      {"infiltration.tif", &infiltration, "cumulative infiltration into the soil at the end of the run", "m", ProductStyle::Depth}};
  const core::Grid<float> final_on_input = to_input(maps.final_depth);  // also summary.json's on_input_grid
  for (const auto& c : cogs) {
    const core::Grid<float> on_input = c.grid == &maps.final_depth ? final_on_input : to_input(*c.grid);
    gis::write_geotiff(out / c.file, on_input, dem.info.grid, {-9999.0, c.what, c.unit, history});
    write_product_style(out / c.file, on_input, c.style, c.unit);
  }

  const double wet_area = products::wet_area(terrain, maps.final_depth, sc.arrival_threshold_m);
  // The same on final_depth.tif's own cells (a geographic DEM's: their area on its ellipsoid), as a
  // GIS user measures it; it differs from the simulation grid's where the DEM was warped.
  double input_wet_area = 0, input_water = 0;
  {
    const std::vector<double> cell_area = gis::cell_area_by_row(dem.info.grid);
    for (int iy = 0; iy < final_on_input.ny; ++iy)
      for (int ix = 0; ix < final_on_input.nx; ++ix) {
        const float d = final_on_input.at(ix, iy);
        if (!std::isfinite(d)) continue;
        input_water += d * cell_area[static_cast<std::size_t>(iy)];
        if (d > sc.arrival_threshold_m) input_wet_area += cell_area[static_cast<std::size_t>(iy)];
      }
  }
  const double max_depth = products::largest_depth(terrain, maps.max_depth);
  nlohmann::json j;
  j["interrupted"] = interrupted;
  j["simulated_time_s"] = run.time();
  j["wall_time_s"] = wall_before + progress.wall_seconds();
  j["engine"] = run.name();
  j["backend"] = {{"rain", rain_backend}, {"flow", flow_backend}};
  j["ranks"] = world->size();
  j["particles"] = {{"now", run.particle_count()}, {"born", run.births()}};
  j["particle_spacing_m"] = run.resolution_m();
  j["volume_m3"] = {{"rain_in", physics::to_m3(b.rain_delivered)},         {"inflow_in", physics::to_m3(b.inflow_delivered)},
                    {"water_held", physics::to_m3(b.held)},                {"outflow", physics::to_m3(b.outflow)},
                    {"counter_remainder", physics::to_m3(b.matrix_remainder + b.inflow_remainder)},
                    {"error", b.error_m3()},                               {"rain_in_flight", physics::to_m3(b.rain_in_flight)},
                    {"rain_fell_outside", physics::to_m3(b.rain_outside)}, {"infiltrated", physics::to_m3(b.infiltrated)}};
  j["mass_balance_closes"] = b.closes();
  j["depth_to_sph_volume_ratio"] = ratio;
  j["wet_area_m2"] = wet_area;
  j["on_input_grid"] = {{"wet_area_m2", input_wet_area}, {"final_water_m3", input_water}, {"warped", dem.transfer.warped()}};
  j["max_depth_m"] = max_depth;
  gis::write_file_atomically(out / "summary.json", j.dump(2) + "\n");
  RunReportInput report_in;
  report_in.dem = &dem;
  report_in.maps = &maps;
  report_in.scenario = &sc;
  report_in.scenario_toml = scenario::to_toml(sc);
  report_in.balance_rows = rows;
  report_in.balance_header = k_balance_header;
  report_in.summary = j;
  if (sc.infiltration_model != "none") report_in.infiltration = &infiltration;
  for (const auto& c : cogs) report_in.products.emplace_back(c.file, std::string(c.what) + " [" + c.unit + "], GeoTIFF (COG) with a QGIS style");
  report_in.products.emplace_back("flood.nc", "depth, water surface, speed and cumulative infiltration over time, CF-NetCDF");
  report_in.products.emplace_back("mass_balance.csv", "the water balance at every output time");
  report_in.products.emplace_back("summary.json", "the run's totals");
  report_in.products.emplace_back(k_scenario_as_run, "the scenario as run (rainflood run this file to repeat it)");
  const fs::path report = write_run_report(out, report_in);
  if (!interrupted) {
    std::error_code ignored;
    fs::remove(out / k_checkpoint, ignored);
  }

  std::cout << fmt::format("run: {:.0f} s simulated in {:.0f} s; rain in {:.4g} m3, inflow {:.4g} m3, water held {:.4g} m3, "
                           "outflow {:.4g} m3, remainder {:.4g} m3, infiltrated {:.4g} m3; balance error {:.3g} m3 ({})\n",
                           run.time(), wall_before + progress.wall_seconds(), physics::to_m3(b.rain_delivered),
                           physics::to_m3(b.inflow_delivered), physics::to_m3(b.held), physics::to_m3(b.outflow),
                           physics::to_m3(b.matrix_remainder + b.inflow_remainder), physics::to_m3(b.infiltrated), b.error_m3(),
                           b.closes() ? "closes exactly" : "DOES NOT CLOSE");
  std::cout << fmt::format("run: maps in {}: max_depth.tif, max_speed.tif, time_of_max_depth.tif, arrival_time.tif, duration.tif, "
                           "hazard.tif, final_depth.tif, infiltration.tif (each with a QGIS .qml style); flood.nc ({} slices), mass_balance.csv, summary.json, {}\n",
                           out.string(), slices, k_scenario_as_run);
  std::cout << fmt::format("run: report {} (open it in a browser), with max_depth.png, hazard.png and arrival_time.png\n",
                           report.string());
  if (interrupted) {
    const std::string why = stop_requested() ? fmt::format("by signal {}", stop_signal())
                                             : fmt::format("by --stop-at-s {:g}", args.stop_at_s);
    std::cerr << fmt::format("rainflood: interrupted {} at t = {:.1f} s; products so far are written and "
                             "`rainflood run --resume {}` continues\n",
                             why, run.time(), out.string());
    return 130;
  }
  return 0;
}

}  // namespace rainflood::app
