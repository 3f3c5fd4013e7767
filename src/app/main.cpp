// The rainflood program: parses the command line, runs one subcommand, and is the only place
// that catches errors: each is printed as one line and turned into a non-zero exit code.
#include <algorithm>
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>

#include <unistd.h>

#include "app/commands.hpp"
#include "backends/backend.hpp"
#include "core/error.hpp"
#include "core/version.hpp"
#include "parallel/comm.hpp"
#include "scenario/scenario.hpp"

namespace {

std::string version_text() {
  const auto gpu = rainflood::backends::gpu_status();
  std::string backends;
  for (const auto& b : rainflood::core::compiled_backends()) backends += (backends.empty() ? "" : ", ") + b;
  const std::string ranks = rainflood::parallel::mpi_built()
                                ? rainflood::parallel::mpi_library() + " (mpirun -np N rainflood run: docs/parallel.md)"
                                : "one (built without MPI)";
  return fmt::format("{}\nbackends: {}\ngpu: {}\nranks: {}", rainflood::core::version_line(), backends,
                     gpu.device_present ? gpu.device_name : "none (" + gpu.detail + ")", ranks);
}

void add_dem_options(CLI::App* cmd, rainflood::app::DemArgs& dem) {
  cmd->add_option("dem", dem.dem, "DEM raster (GeoTIFF, COG, ESRI ASCII grid, VRT, ...)")->required();
  cmd->add_option("--crs", dem.crs, "CRS for a DEM that has none (EPSG:32633, PROJ string or WKT)");
  cmd->add_option("--memory-limit-gib", dem.memory_limit_gib, "memory a run may use [GiB] (default: what is available)");
}

std::string joined(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) s += (i ? " " : "") + std::string(argv[i]);
  return s;
}

}  // namespace

namespace {

/// The command's exit code for an error, after its one line: printed by rank 0 (every rank meets the
/// same bad input), or by any rank for an error of its own; over several ranks every rank then stops.
FILE* g_own_stderr = stderr;  ///< a rank's stderr before ranks other than 0 were silenced

/// Set once a command ends with an error: main then ends without the libraries' exit handlers.
bool g_failed = false;

int fail(const char* what, int code) {
  g_failed = true;
  const auto world = rainflood::parallel::world();
  if (world->rank() == 0) {
    std::cerr << "rainflood: error: " << what << "\n";
  } else if (std::string(what).find("MPI") != std::string::npos) {
    std::fprintf(g_own_stderr, "rainflood (rank %d): error: %s\n", world->rank(), what);
  }
  if (world->size() > 1) world->abort_all("", code);
  return code;
}

int run_main(int argc, char** argv);

}  // namespace

int main(int argc, char** argv) {
  using namespace rainflood;
  // Over MPI ranks every rank runs the same command; rank 0 alone prints and writes files.
  parallel::mpi_start(&argc, &argv);
  const int launched = parallel::launcher_ranks();
  if (!parallel::mpi_built() && launched > 1) {
    if (parallel::launcher_rank() > 0) return 0;  // the one rank is launcher rank 0
    std::cerr << "rainflood: this build has no MPI (configure with RAINFLOOD_WITH_MPI=ON): running on one rank, not the " << launched
              << " the launcher asked for\n";
  }
  // A rank per GPU: chosen before anything asks for one.
  backends::use_gpu_of_this_rank();
  if (parallel::world()->rank() > 0) {
    g_own_stderr = fdopen(dup(fileno(stderr)), "w");
    if (!g_own_stderr || !std::freopen("/dev/null", "w", stdout) || !std::freopen("/dev/null", "w", stderr)) return 1;
  }
  const int rc = run_main(argc, argv);
  parallel::mpi_stop();
  if (g_failed) {
    // An error can leave a library's own state broken: after a write to flood.nc failed for want of
    // space, HDF5's teardown at exit crashed (a segfault in H5F__close_cb). The error is printed and
    // every file of ours is closed, so end without the libraries' exit handlers.
    std::cout.flush();
    std::cerr.flush();
    std::fflush(nullptr);
    std::_Exit(rc);
  }
  return rc;
}

namespace {

int run_main(int argc, char** argv) {
  using namespace rainflood;
  CLI::App cli{"rainflood: rain and SPH surface flow over real terrain, with flood maps for GIS"};
  cli.set_version_flag("--version", version_text());
  cli.require_subcommand(1);

  app::DemArgs info_dem;
  bool info_json = false;
  auto* info = cli.add_subcommand("info", "describe a DEM and the memory a run on it needs");
  add_dem_options(info, info_dem);
  info->add_flag("--json", info_json, "print JSON instead of text");

  app::DemArgs export_dem;
  std::string export_out = "rainflood_export";
  auto* exp = cli.add_subcommand("export", "write the DEM's terrain as GeoTIFF (COG) and CF-NetCDF");
  add_dem_options(exp, export_dem);
  exp->add_option("--out", export_out, "output folder")->capture_default_str();

  std::string samples_out = "sample_dems";
  auto* samples = cli.add_subcommand("make-sample-dems", "regenerate the bundled sample DEMs");
  samples->add_option("dir", samples_out, "output folder")->capture_default_str();

  app::RainArgs r;
  auto* rain = cli.add_subcommand("rain", "run the rain model alone and write the rain delivered to each cell");
  add_dem_options(rain, r.dem);
  rain->add_option("--out", r.out_dir, "output folder")->capture_default_str();
  rain->add_option("--backend", r.backend, "cpu | cuda | auto")->capture_default_str();
  rain->add_option("--rain-mm-h", r.rain_mm_h, "constant intensity [mm/h]")->capture_default_str();
  rain->add_option("--rain-start-s", r.rain_start_s, "start of the constant rain [s]")->capture_default_str();
  rain->add_option("--rain-hours", r.rain_hours, "duration of the constant rain [h]")->capture_default_str();
  rain->add_option("--hyetograph", r.hyetograph, "CSV time_s,intensity_mm_h (replaces the constant rain)");
  rain->add_option("--hyetograph-interpolation", r.hyetograph_interp, "step | linear")->capture_default_str();
  rain->add_option("--rain-grid", r.rain_grid, "CF-NetCDF rain series (time, y, x)");
  rain->add_option("--rain-grid-variable", r.rain_grid_variable, "its variable")->capture_default_str();
  rain->add_option("--rain-grid-list", r.rain_grid_list, "CSV start_s,end_s,file of GeoTIFFs in mm/h");
  rain->add_option("--area-mask", r.area_mask, "raster: rain falls where it is non-zero");
  rain->add_option("--end-hours", r.end_hours, "simulated time [h]")->capture_default_str();
  rain->add_option("--dt-s", r.dt_s, "rain time step [s]")->capture_default_str();
  rain->add_option("--wind-east", r.wind_east, "wind towards the east [m/s]")->capture_default_str();
  rain->add_option("--wind-north", r.wind_north, "wind towards the north [m/s]")->capture_default_str();
  rain->add_option("--drop-diameter-mm", r.drop_diameter_mm, "drop diameter [mm]")->capture_default_str();
  rain->add_option("--site-spacing-m", r.site_spacing_m, "birth-site spacing [m], 0 = DEM cell")->capture_default_str();
  rain->add_option("--seed", r.seed, "random seed")->capture_default_str();

  app::RunArgs run_args;
  auto* run = cli.add_subcommand("run", "the whole pipeline: rain, SPH, carpet; flood maps, flood.nc, mass balance");
  run->add_option("scenario", run_args.scenario_file, "scenario TOML file (optional; flags override it)");
  run->add_option("--resume", run_args.resume_dir, "continue the interrupted run in this output folder");
  run->add_option("--set", run_args.set, "section.key=value for any scenario parameter (repeatable; rainflood scenario-doc)");
  run->add_option("--stop-at-s", run_args.stop_at_s,
                  "stop as SIGTERM does once this simulated time [s] is reached: products so far, a checkpoint, exit 130; "
                  "--resume goes on")
      ->check(CLI::NonNegativeNumber);
  // The common parameters as short flags: each is the registry key it names.
  const std::vector<std::pair<std::string, std::string>> short_flags = {
      {"--dem", "dem.path"}, {"--crs", "dem.crs"}, {"--out", "run.out"}, {"--backend", "run.backend"},
      {"--rain-mm-h", "rain.intensity_mm_h"}, {"--rain-hours", "rain.hours"}, {"--end-hours", "run.end_hours"},
      {"--hyetograph", "rain.hyetograph"}, {"--output-every-s", "run.output_every_s"}, {"--spacing-m", "sph.spacing_m"},
      {"--seed", "run.seed"}};
  std::vector<std::string> short_values(short_flags.size());
  std::vector<CLI::Option*> short_options;
  for (std::size_t k = 0; k < short_flags.size(); ++k) {
    const auto* p = scenario::find(short_flags[k].second);
    short_options.push_back(run->add_option(short_flags[k].first, short_values[k],
                                            p->help + (p->unit.empty() ? "" : " [" + p->unit + "]") + " (" + p->key + ")"));
  }
  std::string keys = "\nScenario parameters (TOML [section] key, or --set section.key=value):\n";
  for (const auto& p : scenario::registry())
    keys += fmt::format("  {:<32} {:<10} default {:<14} {}\n", p.key, p.unit.empty() ? "-" : p.unit, p.def.empty() ? "\"\"" : p.def, p.help);
  run->footer(keys + "Ranges and details: rainflood scenario-doc (docs/scenario.md).");
  auto* doc = cli.add_subcommand("scenario-doc", "print the scenario parameter reference (docs/scenario.md)");

  // The preview (viewer/, issue 7): the same run, drawn.
  app::ViewArgs render_args, preview_args;
  preview_args.frames = 0;
  auto add_view_options = [](CLI::App* cmd, app::ViewArgs& v, bool headless) {
    auto* scenario = cmd->add_option("scenario", v.run.scenario_file, headless ? "scenario TOML file, as for run (or --replay)" : "scenario TOML file, as for run");
    if (!headless) scenario->required();
    cmd->add_option("--set", v.run.set, "section.key=value for any scenario parameter (repeatable)");
    cmd->add_option("--every", v.every, "coupled steps between frames")->capture_default_str();
    cmd->add_option("--frames", v.frames, headless ? "frames to write" : "stop after this many frames (0 = until the window closes)")
        ->capture_default_str();
    cmd->add_option("--width", v.width, "image width [pixels]")->capture_default_str();
    cmd->add_option("--height", v.height, "image height [pixels]")->capture_default_str();
    cmd->add_option("--environment", v.environment, "equirectangular PNG environment map (default: a built-in overcast sky)");
    cmd->add_flag("--particles", v.particles, "draw the SPH particles instead of the carpet water");
    cmd->add_flag("--no-rain", v.no_rain, "do not draw the rain streaks");
    cmd->add_flag("--no-splashes", v.no_splashes, "do not draw the splashes");
    cmd->add_flag("--no-overlay", v.no_overlay, "no FPS and stage times in the corner");
    cmd->add_option("--exaggeration", v.exaggeration, "vertical exaggeration")->capture_default_str();
    cmd->add_option("--drop-scale", v.drop_scale, "drawn streak width / drop diameter (drops are far below a pixel)")->capture_default_str();
    cmd->add_option("--azimuth", v.azimuth_deg, "camera azimuth, degrees counter-clockwise from east")->capture_default_str();
    cmd->add_option("--elevation", v.elevation_deg, "camera elevation above the horizon [degrees]")->capture_default_str();
    cmd->add_option("--distance", v.distance_m, "camera distance from the DEM's centre [m] (0 = frame the DEM)")->capture_default_str();
    cmd->add_option("--drape", v.drape, "an image to drape over the terrain: an orthophoto (RGB) or land cover (a colour table) GDAL can read");
    cmd->add_option("--water-colours", v.water_colours,
                    "shaded (reflection and absorption), depth or speed (the report's depth or speed colours, with a legend)")
        ->capture_default_str();
    cmd->add_option("--depth-top", v.depth_top_m, "the depth colours' top [m] (0 = a round ceiling of the deepest water so far)")->capture_default_str();
    cmd->add_option("--speed-top", v.speed_top_m_s, "the speed colours' top [m/s] (0 = a round ceiling of the fastest wet cell so far)")
        ->capture_default_str();
    if (!headless) cmd->add_option("--screenshot", v.screenshot, "write the window's last frame to this PNG (with --frames)");
    if (headless) {
      cmd->add_option("--out", v.out_dir, "folder for frame_00000.png ...")->capture_default_str();
      cmd->add_flag("--video", v.video, "also assemble preview.mp4 with ffmpeg (it must be installed)");
      cmd->add_option("--orbit", v.orbit_deg, "degrees the camera turns about the terrain per frame (counter-clockwise seen from above)")->capture_default_str();
      cmd->add_option("--camera-path", v.camera_path,
                      "a CSV of camera key frames, t_s,azimuth_deg,elevation_deg,distance_m[,target_east_m,target_north_m], "
                      "interpolated at each frame's simulated time");
      cmd->add_option("--per-hour", v.frames_per_hour, "frames per simulated hour, for a time-lapse (instead of --every)")->capture_default_str();
      cmd->add_option("--replay", v.replay, "draw a finished run's flood.nc (its depth slices; --every K: every K-th slice) instead of simulating");
    }
  };
  auto* render = cli.add_subcommand("render", "headless PNG frames of a run (EGL: the GPU's, or Mesa's software renderer)");
  add_view_options(render, render_args, true);
  auto* preview = cli.add_subcommand("preview", "a window that simulates and draws the run live");
  add_view_options(preview, preview_args, false);
  preview->footer("Controls: left mouse drag or arrow keys orbit; mouse wheel or +/- zoom; P SPH particles / carpet water;\n"
                  "C shaded water / depth colours / speed colours; R rain; S splashes; O overlay; ] faster, [ slower (coupled steps per frame);\n"
                  "right click: depth and speed under the pointer; Space pause; Esc or Q quit.");

  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e);
  }

  const std::string command_line = joined(argc, argv);
  try {
    if (parallel::world()->size() > 1 && !*run)
      throw ConfigError("mpirun started " + std::to_string(parallel::world()->size()) +
                        " ranks: only `rainflood run` splits its work over ranks; expected one rank for this command");
    if (*info) return app::run_info(info_dem, info_json);
    if (*exp) return app::run_export(export_dem, export_out, command_line);
    if (*samples) return app::run_make_sample_dems(samples_out, command_line);
    if (*rain) return app::run_rain(r, command_line);
    if (*doc) {
      std::cout << scenario::markdown_reference();
      return 0;
    }
    if (*render) return app::run_render(render_args, command_line);
    if (*preview) return app::run_preview(preview_args);
    if (*run) {
      // No scenario, no flags: say how to start, not which key is missing.
      if (run_args.scenario_file.empty() && run_args.resume_dir.empty() && run_args.set.empty() &&
          std::none_of(short_options.begin(), short_options.end(), [](const CLI::Option* o) { return o->count() > 0; })) {
        std::cout << "usage: rainflood run SCENARIO.toml [--set section.key=value ...]\n"
                     "       rainflood run --dem DEM.tif --rain-mm-h 50 --rain-hours 1 --end-hours 3 --out DIR\n"
                     "       rainflood run --resume DIR\n"
                     "example: rainflood run sample_dems/demo.toml\n"
                     "Every option: rainflood run --help; every scenario key: rainflood scenario-doc (docs/scenario.md).\n";
        return 2;
      }
      for (std::size_t k = 0; k < short_flags.size(); ++k)
        if (short_options[k]->count()) run_args.flags.emplace_back(short_flags[k].second, short_values[k]);
      return app::run_flood(run_args, command_line);
    }
  } catch (const ConfigError& e) {
    return fail(e.what(), 2);
  } catch (const InputError& e) {
    return fail(e.what(), 2);
  } catch (const BackendUnavailable& e) {
    return fail(e.what(), 3);
  } catch (const std::exception& e) {
    return fail(e.what(), 1);
  }
  return 1;
}

}  // namespace
