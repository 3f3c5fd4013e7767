// Preview benchmark: frames per second of headless rendering (EGL: the GPU's, or Mesa's llvmpipe).
// 1. Paper Table I's configurations: the small sample valley (48 x 36 cells of 8 m) under 100 mm/h,
//    simulated and drawn each frame (one coupled step of 0.1 s per frame), with three particle
//    sizes standing for the paper's precipitation scale K = 3, 4, 5 (particle volume x1, x2, x4:
//    fewer SPH particles, as the paper's 7619, 5734 and 2528), in its three modes: R+CD+SPH (the
//    particles drawn), R+CD+SPH+C (the carpet water), R+CD+SPH+C+S (and splashes).
// 2. A large scene drawn alone (no simulation): 1e6 rain drops, 1e6 SPH particles or a 2048 x 2048
//    carpet, splashes.
// The baseline in the same process is the terrain alone (no water, rain or splashes).
//
// Usage: render_bench [--frames N] [--width W] [--height H] [--warmup-steps S] [--skip-table] [--skip-large]
//   S: coupled steps of 0.1 s before the Table I frames are timed (default 3000: 5 min of storm)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>

#include "backends/backend.hpp"
#include "carpet/carpet.hpp"
#include "pipeline/flow_engine.hpp"
#include "rain/rain_setup.hpp"
#include "sph/solver.hpp"
#include "terrain/sample_dems.hpp"
#include "viewer/app/frame_builder.hpp"
#include "viewer/gl/gl.hpp"
#include "viewer/gl/gl_context.hpp"
#include "viewer/gl/scene_renderer.hpp"

using namespace rainflood;
using namespace rainflood::viewer;

namespace {

using Clock = std::chrono::steady_clock;

struct Mode {
  const char* name;
  bool particles, water, splashes, rain;
};

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

void table_one(int frames, int w, int h, int warmup) {
  terrain::Terrain t;
  for (auto& d : terrain::make_sample_dems())
    if (d.file_name == "valley_utm33n_8m_small.tif") t = d.terrain;
  std::printf("\n== Table I: the small sample valley, %d x %d cells of %.0f m, 100 mm/h, one 0.1 s coupled step per frame, %d x %d\n",
              t.nx(), t.ny(), t.dx, w, h);
  std::printf("%-4s %-14s %8s %10s %8s %9s %9s %9s %9s %9s\n", "K", "mode", "FPS", "particles", "drops", "rain ms", "SPH ms", "carpet ms",
              "read ms", "draw ms");
  const Mode modes[] = {{"R+CD+SPH", true, false, false, true}, {"R+CD+SPH+C", false, true, false, true}, {"R+CD+SPH+C+S", false, true, true, true}};
  for (int k = 3; k <= 5; ++k) {
    const double spacing = 0.5 * std::cbrt(std::pow(2.0, k - 3));
    for (const Mode& m : modes) {
      rain::Storm storm;
      storm.uniform = rain::Hyetograph::constant(100.0, 0.0, 3600.0);
      rain::RainConfig rc;
      rc.birth_height_m = 20;
      std::string chosen;
      auto rain = backends::make_rain_model(backends::Backend::Auto, rain::make_rain_setup(t, rc, rain::RainArea{}), storm,
                                            terrain::dry_surface(t), static_cast<float>(t.dx), static_cast<float>(t.dy), chosen);
      sph::SphConfig cfg;
      cfg.spacing_m = spacing;
      cfg.expected_depth_m = 0.3;
      cfg.manning_n = 0.035;
      auto solver = backends::make_sph_solver(backends::Backend::Auto, t, cfg, chosen);
      const double particle_spacing = solver->run().spacing_m;
      carpet::CarpetConfig cc;
      auto carpet = backends::make_carpet(backends::Backend::Auto, t, cc, particle_spacing);
      auto coupling = std::make_unique<pipeline::Coupling>(t, std::move(rain), std::move(solver), sph::InflowSet({}, 0), 1);
      coupling->set_carpet(carpet.get());
      coupling->set_hand_off(backends::make_hand_off(t, coupling->rain(), coupling->sph(), carpet.get()));
      const auto engine = pipeline::make_sph3d_engine(std::move(coupling), std::move(carpet), t);
      pipeline::FlowEngine& run = *engine;
      run.set_stage_timing(true);
      RenderOptions opt;
      opt.rain_coverage = 0;  // every drop: the benchmark measures the streaks' cost
      opt.show_particles = m.particles;
      opt.water = m.water;
      opt.splashes = m.splashes;
      opt.vertical_exaggeration = 3;
      SceneRenderer r(t, default_environment(), opt);
      FrameBuilder fb(t, r, 0.002);
      OrbitCamera cam;
      cam.target = r.centre();
      cam.distance = 2.2 * r.radius();
      OffscreenTarget target(w, h);
      target.bind();
      for (int s = 0; s < warmup; ++s) run.step(0.1);  // 5 min of storm first (default): the water has gathered
      pipeline::StageSeconds stages;
      double read_s = 0, draw_s = 0;
      const auto t0 = Clock::now();
      for (int f = 0; f < frames; ++f) {
        const pipeline::CoupledStep st = run.step(0.1);
        stages.rain += st.seconds.rain;
        stages.sph += st.seconds.sph;
        stages.carpet += st.seconds.carpet;
        const auto a = Clock::now();
        fb.capture(run, m.particles, f);
        read_s += seconds_since(a);
        const auto b = Clock::now();
        r.draw(fb.frame_data(""), cam, w, h);
        glFinish();
        draw_s += seconds_since(b);
      }
      const double wall = seconds_since(t0);
      std::printf("%-4d %-14s %8.1f %10lld %8zu %9.2f %9.2f %9.2f %9.2f %9.2f\n", k, m.name, frames / wall,
                  static_cast<long long>(run.particle_count()), fb.drop_count(), 1e3 * stages.rain / frames, 1e3 * stages.sph / frames,
                  1e3 * stages.carpet / frames, 1e3 * read_s / frames, 1e3 * draw_s / frames);
      std::fflush(stdout);
    }
  }
}

void large_scene(int frames, int w, int h) {
  const int n = 2048;
  terrain::Terrain t;
  t.elevation = core::Grid<float>(n, n, 0.0f);
  t.valid = core::Grid<std::uint8_t>(n, n, 1);
  t.dx = t.dy = 1.0;
  t.grid.nx = t.grid.ny = n;
  core::Grid<float> depth(n, n, 0.0f);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double x = i / 2048.0, y = j / 2048.0;
      const float z = static_cast<float>(20 * std::sin(6.2832 * 2 * x) * std::cos(6.2832 * 1.5 * y) + 30 * x);
      t.elevation.at(i, j) = z;
      depth.at(i, j) = std::max(0.0f, 5.0f - z);  // lakes below 5 m
    }
  float lowest = 1e30f;
  for (float z : t.elevation.data) lowest = std::min(lowest, z);
  std::mt19937 gen(5);
  std::uniform_real_distribution<float> u(0.0f, 2048.0f), hgt(0.0f, 60.0f);
  std::vector<float> drops, vel, particles;
  for (int k = 0; k < 1000000; ++k) {
    drops.insert(drops.end(), {u(gen), u(gen), hgt(gen) + 30.0f});
    vel.insert(vel.end(), {0.3f, 0.0f, -6.5f});
  }
  for (int k = 0; particles.size() < 3000000; ++k) {
    const float x = u(gen), y = u(gen);
    const int i = static_cast<int>(x), j = 2047 - static_cast<int>(y);
    if (depth.at(i, j) > 0.2f) particles.insert(particles.end(), {x, y, 4.8f - lowest});  // world z: above the lowest terrain
  }
  std::vector<Splash> splashes;
  for (int k = 0; k < 20000; ++k) splashes.push_back({Eigen::Vector3f(u(gen), u(gen), 5.0f - lowest), Eigen::Vector3f(0, 0, 1), k % 3, 0});
  std::printf("\n== large scene, drawn only: %d x %d carpet, 1e6 rain drops, 1e6 SPH particles, 2e4 splashes, %d x %d\n", n, n, w, h);
  std::printf("%-34s %8s %10s %9s\n", "what is drawn", "FPS", "ms/frame", "vs terrain");
  RenderOptions opt;
  opt.max_mesh_side = 2048;
  opt.rain_coverage = 0;  // all 1e6 streaks, as issue 23 asks
  SceneRenderer r(t, default_environment(), opt);
  OrbitCamera cam;
  cam.target = r.centre();
  cam.distance = 2.2 * r.radius();
  OffscreenTarget target(w, h);
  target.bind();
  struct Case {
    const char* name;
    bool water, particles, rain, splashes;
  } cases[] = {{"terrain alone (baseline)", false, false, false, false},
               {"terrain + 2048^2 carpet", true, false, false, false},
               {"terrain + carpet + 1e6 rain", true, false, true, false},
               {"terrain + carpet + rain + splashes", true, false, true, true},
               {"terrain + 1e6 SPH particles + rain", false, true, true, false}};
  double base = 0;
  for (const Case& c : cases) {
    r.options().water = c.water;
    r.options().show_particles = c.particles;
    r.options().rain = c.rain;
    r.options().splashes = c.splashes;
    FrameData f;
    f.depth = c.water ? &depth : nullptr;
    f.particle_xyz = &particles;
    f.particle_radius_m = 0.25f;
    f.drop_xyz = &drops;
    f.drop_velocity = &vel;
    f.splashes = &splashes;
    r.draw(f, cam, w, h);  // warm-up
    glFinish();
    const auto t0 = Clock::now();
    for (int k = 0; k < frames; ++k) {
      f.frame = k % 6;
      r.draw(f, cam, w, h);
    }
    glFinish();
    const double ms = 1e3 * seconds_since(t0) / frames;
    if (base == 0) base = ms;
    std::printf("%-34s %8.1f %10.2f %8.2fx\n", c.name, 1e3 / ms, ms, ms / base);
    std::fflush(stdout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 60, w = 1280, h = 720, warmup = 3000;
  bool table = true, large = true;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--frames") && a + 1 < argc) frames = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--width") && a + 1 < argc) w = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--height") && a + 1 < argc) h = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--warmup-steps") && a + 1 < argc) warmup = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--skip-table")) table = false;
    else if (!std::strcmp(argv[a], "--skip-large")) large = false;
    else {
      std::fprintf(stderr, "render_bench: unknown option %s (expected --frames, --width, --height, --warmup-steps, --skip-table, --skip-large)\n", argv[a]);
      return 2;
    }
  }
  const auto context = make_headless_context();
  std::printf("render_bench: %s; simulation backends: %s\n", context->description().c_str(),
              backends::gpu_status().device_present ? backends::gpu_status().device_name.c_str() : "cpu-openmp (no GPU)");
  if (table) table_one(frames, w, h, warmup);
  if (large) large_scene(frames, w, h);
  return 0;
}
