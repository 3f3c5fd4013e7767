#pragma once
// The subcommands of the rainflood program. Each returns the process exit code; errors are thrown
// as rainflood::Error and turned into one line by main().
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace rainflood::app {

struct DemArgs {
  std::string dem;
  std::string crs;                       ///< --crs for DEMs without one
  std::optional<double> memory_limit_gib;
  std::string engine = "sph3d";          ///< whose memory model the DEM's size is checked against (run.engine)
  double shallow_resolution_m = 0.0;     ///< shallow.resolution_m for that check (0 = the DEM cell)
};

int run_info(const DemArgs& dem, bool json);
int run_export(const DemArgs& dem, const std::string& out_dir, const std::string& command_line);
int run_make_sample_dems(const std::string& out_dir, const std::string& command_line);

struct RainArgs {
  DemArgs dem;
  std::string out_dir = "rainflood_rain";
  std::string backend = "auto";
  double rain_mm_h = 50.0;
  double rain_start_s = 0.0;
  double rain_hours = 1.0;
  std::string hyetograph;          ///< CSV time_s,intensity_mm_h
  std::string hyetograph_interp = "step";
  std::string rain_grid;           ///< CF-NetCDF series
  std::string rain_grid_variable = "rain";
  std::string rain_grid_list;      ///< CSV start_s,end_s,file
  std::string area_mask;           ///< raster, non-zero = rain
  double end_hours = 1.0;
  double dt_s = 0.1;
  double output_every_s = 600.0;
  double wind_east = 0.0;
  double wind_north = 0.0;
  double drop_diameter_mm = 2.0;
  double site_spacing_m = 0.0;
  std::uint64_t seed = 1;
};

int run_rain(const RainArgs& args, const std::string& command_line);

struct RunArgs {
  std::string scenario_file;             ///< TOML; optional
  std::string resume_dir;                ///< --resume DIR
  std::vector<std::string> set;          ///< --set key=value, applied after the file
  std::vector<std::pair<std::string, std::string>> flags;  ///< short flags, as registry key and text
  double stop_at_s = -1;                 ///< --stop-at-s: stop as SIGTERM would at the first step ending at or after it [s simulated]; < 0 = never
};

/// `rainflood run`: the whole pipeline, DEM to flood maps (issue 5).
int run_flood(const RunArgs& args, const std::string& command_line);

/// `rainflood preview` (a window) and `rainflood render` (headless PNG frames), issue 7: the run of a
/// scenario, drawn as it goes. Built with the viewer (viewer/); without it both say so and stop.
struct ViewArgs {
  RunArgs run;                       ///< the scenario and --set, as for `run`
  int frames = 120;                  ///< render: frames to write
  int every = 5;                     ///< coupled steps between frames
  std::string out_dir = "rainflood_frames";
  int width = 1280;
  int height = 720;
  std::string environment;           ///< equirectangular PNG; empty = the built-in sky
  bool particles = false;            ///< SPH particles instead of the carpet water
  bool no_rain = false;
  bool no_splashes = false;
  bool no_overlay = false;
  bool video = false;                ///< render: assemble the frames with ffmpeg
  std::string screenshot;            ///< preview: the last frame's window contents as PNG
  double exaggeration = 1.0;         ///< vertical
  double drop_scale = 40.0;          ///< drawn streak width / drop diameter
  double azimuth_deg = -60.0;
  double elevation_deg = 20.0;
  double distance_m = 0.0;           ///< 0 = frame the whole DEM
  std::string water_colours = "shaded";  ///< "shaded" (Fresnel, absorption), "depth" or "speed" (the report's colours and a legend)
  double depth_top_m = 0.0;          ///< the depth colours' top [m]; 0 = a round ceiling of the deepest water so far
  double speed_top_m_s = 0.0;        ///< the speed colours' top [m/s]; 0 = a round ceiling of the fastest wet cell so far
  std::string replay;                ///< render: a finished run's flood.nc to draw instead of simulating
  std::string drape;                 ///< an image over the terrain (orthophoto, land cover); empty = the elevation ramp
  double frames_per_hour = 0;        ///< render: frames per simulated hour (a time-lapse); 0 = --every decides
  double orbit_deg = 0;              ///< render: degrees the camera turns about the terrain per frame
  std::string camera_path;           ///< render: a CSV of camera key frames at simulated times (viewer/gl/camera_path.hpp)
};

int run_render(const ViewArgs& args, const std::string& command_line);
int run_preview(const ViewArgs& args);

}  // namespace rainflood::app
