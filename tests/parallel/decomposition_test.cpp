// The shallow-water engine over MPI ranks (issue 22): the same scene on this run's ranks and, on rank 0,
// on one rank alone (a solver with the local communicator); the particles, the maps and the volumes
// must agree bit for bit. ctest runs it under `mpirun --oversubscribe -np 1, 2 and 4`; every rank runs
// every test, and only rank 0 compares (a failure on it fails mpirun).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

#include "parallel/comm.hpp"
#include "pipeline/flow_engine.hpp"
#include "rain/rain_model.hpp"
#include "rain/rain_setup.hpp"
#include "shallow/mirror_passes.hpp"
#include "shallow/shallow_scenes.hpp"
#include "shallow/shallow_solver.hpp"
#include "backends/backend.hpp"
#if RAINFLOOD_HAS_CUDA
#include "kernels/cuda_backend.hpp"
#endif

namespace rainflood {
namespace {

using physics::VolumeCount;
using physics::VolumeTotal;
using test_support::closed_config;
using test_support::fill_to_surface;
using test_support::same_bits;
using test_support::shaped_terrain;

/// Everything a run ends with, with the particles in the canonical order (y, x, then the rest).
struct Outcome {
  shallow::SolverState state;
  core::Grid<float> depth, speed;
  VolumeTotal held = 0, outflow = 0;
  std::int64_t count = 0, splits = 0, merges = 0;
};

/// The particles in the canonical order (y, x, then the rest): the same set, whatever the ranks.
shallow::Particles canonical(const shallow::Particles& p) {
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return std::tie(p.y[a], p.x[a], p.volume[a], p.u[a], p.v[a], p.h[a], p.d[a]) <
           std::tie(p.y[b], p.x[b], p.volume[b], p.u[b], p.v[b], p.h[b], p.d[b]);
  });
  shallow::Particles sorted;
  for (std::size_t i : order) sorted.push_copy(p, i);
  return sorted;
}

Outcome outcome_of(shallow::Solver& s) {
  Outcome o;
  o.state = s.save_state();
  o.depth = s.depth_map();
  o.speed = s.speed_map();
  o.held = s.held();
  o.outflow = s.outflow();
  o.count = s.particle_count();
  o.splits = s.splits();
  o.merges = s.merges();
  o.state.particles = canonical(o.state.particles);
  return o;
}

/// The first particle field that differs, or "".
std::string first_difference(const shallow::Particles& p, const shallow::Particles& q) {
  if (p.size() != q.size()) return "particle count " + std::to_string(p.size()) + " vs " + std::to_string(q.size());
  if (!same_bits(p.x, q.x) || !same_bits(p.y, q.y)) return "positions";
  if (!same_bits(p.u, q.u) || !same_bits(p.v, q.v)) return "velocities";
  if (!same_bits(p.d, q.d) || !same_bits(p.h, q.h)) return "depths or smoothing lengths";
  if (!same_bits(p.volume, q.volume)) return "volumes";
  return "";
}

/// The first particle field or map that differs, or "".
std::string first_difference(const Outcome& a, const Outcome& b) {
  const shallow::Particles &p = a.state.particles, &q = b.state.particles;
  if (a.count != b.count) return "particle count " + std::to_string(a.count) + " vs " + std::to_string(b.count);
  if (a.held != b.held) return "held volume";
  if (a.outflow != b.outflow) return "outflow";
  if (a.splits != b.splits || a.merges != b.merges) return "splits or merges";
  if (const std::string d = first_difference(p, q); !d.empty()) return d;
  if (!same_bits(a.depth.data, b.depth.data)) return "depth map";
  if (!same_bits(a.speed.data, b.speed.data)) return "speed map";
  return "";
}

/// A scene: the terrain, the water at the start, and what happens every step (rain, say).
struct Scene {
  terrain::Terrain terrain;
  shallow::ShallowConfig config;
  shallow::Particles water;
  /// Rain as mass before step k, or an empty grid.
  std::function<core::Grid<VolumeCount>(long)> rain_before;
  /// Where the solver's depth, force and kick-drift passes run (a GPU, through host buffers); empty:
  /// the solver's own threads.
  std::function<std::unique_ptr<shallow::ParticlePasses>()> passes;
};

/// Runs `steps` steps of the scene on `comm`'s ranks, at the stable step (at most max_dt), or until
/// t_end [s].
Outcome run_scene(const Scene& sc, const std::shared_ptr<parallel::Comm>& comm, long steps, double max_dt, double t_end) {
  auto s = shallow::make_cpu_solver(sc.terrain, sc.config, comm, sc.passes ? sc.passes() : nullptr);
  s->add_particles(sc.water);
  for (long k = 0; k < steps && s->time() < t_end - 1e-9; ++k) {
    if (sc.rain_before) {
      const core::Grid<VolumeCount> rain = sc.rain_before(k);
      if (!rain.data.empty()) {
        (void)s->wet_cells();
        s->add_cell_volume(rain);
      }
    }
    (void)s->step(std::min({max_dt, s->stable_dt(), t_end - s->time()}));
  }
  return outcome_of(*s);
}

/// Runs the scene on this run's ranks and, on rank 0, on one rank (`alone`, or the same scene); rank 0
/// asserts they are the same.
void expect_same_on_every_rank_count(const Scene& sc, long steps, double max_dt, double t_end, Outcome* ranks_out = nullptr,
                                     const Scene* alone = nullptr) {
  const std::shared_ptr<parallel::Comm> world = parallel::world();
  const Outcome many = run_scene(sc, world, steps, max_dt, t_end);
  if (ranks_out) *ranks_out = many;
  if (world->rank() != 0) return;
  const Outcome one = run_scene(alone ? *alone : sc, parallel::local_comm(), steps, max_dt, t_end);
  std::printf("%d rank(s): %lld particles, %lld splits, %lld merges, held %.6f m3, outflow %.6f m3\n", world->size(),
              static_cast<long long>(many.count), static_cast<long long>(many.splits), static_cast<long long>(many.merges),
              physics::to_m3(many.held), physics::to_m3(many.outflow));
  EXPECT_EQ(first_difference(many, one), "") << "on " << world->size() << " ranks against one";
}

TEST(Decomposition, ADamBreakAlongTheStripsIsTheOneRankRunBitForBit) {
  // Ritter's dam break (tests/shallow: RitterOnADryBed) turned to run along y, across the strips' edges:
  // a channel 4 m x 200 m of 0.5 m cells, 1 m of water behind y = 90 m, for 8 s.
  const double h0 = 1.0, dam = 90.0, t_end = 8.0, g = 9.81;
  Scene sc{shaped_terrain(8, 400, 0.5, [](double, double) { return 0.0; }), closed_config(), {}, {}, {}};
  sc.water = fill_to_surface(sc.terrain, 0.5, [&](double, double y) { return y < dam ? h0 : 0.0; });
  Outcome many;
  expect_same_on_every_rank_count(sc, 100000, 1.0, t_end, &many);
  // The front against Ritter's, as on one rank: where the mean depth across the channel falls to 5 mm
  // (Ritter: 2 sqrt(g h0) t less sqrt(9 g 0.005) t), within 2 h as along x (RitterOnADryBed); the
  // profile behind it within 5 % (L1). Before the split's hexagon turned with the velocity, a front
  // along y lagged by 3.8 m (along x by 1.3 m).
  const double c0 = std::sqrt(g * h0), thin = 0.005;
  double front = dam, err = 0, norm = 0;
  for (int iy = 0; iy < many.depth.ny; ++iy) {
    double d = 0;
    for (int ix = 0; ix < many.depth.nx; ++ix) d += static_cast<double>(many.depth.at(ix, iy)) / many.depth.nx;
    const double xi = ((iy + 0.5) * 0.5 - dam) / t_end;
    const double exact = xi >= 2 * c0 ? 0.0 : (xi > -c0 ? std::pow(2 * c0 - xi, 2) / (9 * g) : h0);
    if (exact > thin) err += std::fabs(d - exact), norm += exact;
    if (d > thin) front = std::max(front, (iy + 1) * 0.5);
  }
  const double exact_front = dam + (2 * c0 - std::sqrt(9 * g * thin)) * t_end;
  if (parallel::world()->rank() == 0)
    std::printf("Ritter along the strips: front %.2f m (Ritter %.2f m), L1 %.3f\n", front, exact_front, err / norm);
  EXPECT_LT(std::fabs(front - exact_front), 2 * 1.3 * 0.5);
  EXPECT_LT(err / norm, 0.05);
}

/// A valley 24 m x 48 m of 1 m cells falling 2 % to the south, with a pond at its middle [m].
double valley_bed(double x, double y) {
  const double across = 0.05 * std::fabs(x - 12.0), along = 0.02 * (48.0 - y);
  const double pond = -0.4 * std::exp(-((x - 12) * (x - 12) + (y - 24) * (y - 24)) / 20.0);
  return along + across + pond;
}

/// The valley with open edges, Manning friction, splitting and merging at the 1 m resolution; 1 mm of
/// rain on every cell every 5 steps, and a point inflow's worth on one cell.
Scene rained_valley_scene() {
  Scene sc{shaped_terrain(24, 48, 1.0, valley_bed), shallow::ShallowConfig{}, {}, {}, {}};
  sc.config.edges_open = true;
  const auto nx = sc.terrain.nx(), ny = sc.terrain.ny();
  sc.rain_before = [nx, ny](long k) {
    if (k % 5 != 0) return core::Grid<VolumeCount>{};
    core::Grid<VolumeCount> g(nx, ny, static_cast<VolumeCount>(1e-3 / physics::k_volume_unit_m3));  // 1 mm on 1 m2
    g.at(12, 4) += static_cast<VolumeCount>(0.05 / physics::k_volume_unit_m3);
    return g;
  };
  return sc;
}

TEST(Decomposition, RainOnAValleyWithAnOutletIsTheOneRankRunBitForBit) {
  const Scene sc = rained_valley_scene();
  const auto nx = sc.terrain.nx(), ny = sc.terrain.ny();
  Outcome many;
  expect_same_on_every_rank_count(sc, 400, 0.5, 1e30, &many);
  // The balance on every rank: what came in is held or went out, to the count.
  const VolumeTotal in = 80 * (static_cast<VolumeTotal>(nx * ny) * static_cast<VolumeTotal>(1e-3 / physics::k_volume_unit_m3) +
                               static_cast<VolumeTotal>(0.05 / physics::k_volume_unit_m3));
  EXPECT_EQ(many.held + many.outflow, in);
  EXPECT_GT(many.outflow, 0u) << "the outlet drained some";
  EXPECT_GT(many.merges + many.splits, 0) << "the resolution was kept at the strips' edges too";
}

TEST(Decomposition, PassesThroughHostBuffersOnEveryRankAreTheOneRankRunBitForBit) {
  // A rank per GPU keeps its particles, halo and merge on the host and hands the depth, force and
  // kick-drift passes to its device; here each rank hands them to the host mirror of a device
  // (tests/shallow/mirror_passes.hpp), which keeps its own copies between the passes. The valley on
  // these ranks equals one rank's plain run, bit for bit.
  Scene sc = rained_valley_scene();
  const Scene plain = sc;
  sc.passes = [] { return test_support::make_mirror_passes(); };
  expect_same_on_every_rank_count(sc, 400, 0.5, 1e30, nullptr, &plain);
}

#if RAINFLOOD_HAS_CUDA
TEST(Decomposition, PassesOnEachRanksGpuAreTheOneRankRunBitForBit) {
  // The same with the CUDA passes (kernels/shallow_cuda_passes.cu), every rank on its GPU of the node
  // (or all on one): these ranks against one GPU rank, bit for bit, and against the CPU passes: the
  // same water to the count and the particles close.
  if (!backends::gpu_status().device_present) GTEST_SKIP() << "no GPU: " << backends::gpu_status().detail;
  Scene sc = rained_valley_scene();
  const Scene plain = sc;
  sc.passes = [] { return cuda::make_cuda_particle_passes(); };
  Outcome many;
  expect_same_on_every_rank_count(sc, 400, 0.5, 1e30, &many);
  if (parallel::world()->rank() != 0) return;
  const Outcome cpu = run_scene(plain, parallel::local_comm(), 400, 0.5, 1e30);
  EXPECT_EQ(many.held + many.outflow, cpu.held + cpu.outflow) << "the water in and out, to the count";
  double depth_diff = 0, depth_top = 0;
  for (std::size_t c = 0; c < cpu.depth.size(); ++c) {
    depth_diff = std::max(depth_diff, static_cast<double>(std::fabs(many.depth.data[c] - cpu.depth.data[c])));
    depth_top = std::max(depth_top, static_cast<double>(cpu.depth.data[c]));
  }
  std::printf("cuda passes against cpu passes after 400 steps: %lld vs %lld particles, depth maps within %.3g m (deepest %.3g m)\n",
              static_cast<long long>(many.count), static_cast<long long>(cpu.count), depth_diff, depth_top);
  EXPECT_LT(depth_diff, 0.05 * depth_top);
}
#endif

TEST(Decomposition, AStateSavedOnTheseRanksContinuesOnOneRankBitForBit) {
  Scene sc{shaped_terrain(8, 400, 0.5, [](double, double) { return 0.0; }), closed_config(), {}, {}, {}};
  sc.water = fill_to_surface(sc.terrain, 0.5, [](double, double y) { return y < 90.0 ? 1.0 : 0.0; });
  const std::shared_ptr<parallel::Comm> world = parallel::world();
  auto s = shallow::make_cpu_solver(sc.terrain, sc.config, world);
  s->add_particles(sc.water);
  for (int k = 0; k < 60; ++k) (void)s->step(std::min(1.0, s->stable_dt()));
  const shallow::SolverState saved = s->save_state();  // every rank's particles
  for (int k = 0; k < 60; ++k) (void)s->step(std::min(1.0, s->stable_dt()));
  const Outcome straight = outcome_of(*s);
  // Restored on these ranks again, and on one rank alone.
  auto again = shallow::make_cpu_solver(sc.terrain, sc.config, world);
  again->restore_state(saved);
  for (int k = 0; k < 60; ++k) (void)again->step(std::min(1.0, again->stable_dt()));
  EXPECT_EQ(first_difference(outcome_of(*again), straight), "") << "restored on " << world->size() << " ranks";
  if (world->rank() != 0) return;
  auto alone = shallow::make_cpu_solver(sc.terrain, sc.config, parallel::local_comm());
  alone->restore_state(saved);
  for (int k = 0; k < 60; ++k) (void)alone->step(std::min(1.0, alone->stable_dt()));
  EXPECT_EQ(first_difference(outcome_of(*alone), straight), "") << "saved on " << world->size() << " ranks, restored on one";
}

/// The shallow engine on the valley (open edges) with its rain model, on `comm`'s ranks: each rank
/// steps its share of the drops, blown north across the strips' edges (rows of cells) by a 1.5 m/s wind.
std::unique_ptr<pipeline::FlowEngine> rained_valley(const terrain::Terrain& t, const std::shared_ptr<parallel::Comm>& comm) {
  rain::RainConfig rc;
  rc.wind_north_m_s = 1.5;
  rc.wind_east_m_s = 0.5;
  rain::RainSetup setup = rain::make_rain_setup(t, rc, {});
  if (comm->size() > 1) setup = rain::share_of_drops(setup, comm->rank(), comm->size());
  rain::Storm storm;
  storm.uniform = rain::Hyetograph::constant(150.0, 0.0, 200.0);  // 8.3 mm in 200 s
  auto rain_model = rain::make_cpu_rain_model(std::move(setup), std::move(storm), terrain::dry_surface(t), static_cast<float>(t.dx),
                                              static_cast<float>(t.dy));
  shallow::ShallowConfig c;
  c.edges_open = true;
  return pipeline::make_shallow_engine(t, std::move(rain_model), shallow::make_cpu_solver(t, c, comm), {}, comm);
}

void run_to(pipeline::FlowEngine& e, double t_end) {
  while (e.time() < t_end - 1e-9) (void)e.step(e.rain().max_step(std::min(0.5, t_end - e.time())));
}

/// What a rained run ends with (collective: the balance and the state are summed over the ranks).
struct RainedOutcome {
  pipeline::WaterBalance balance;
  pipeline::EngineState state;
  core::Grid<float> depth;
};

RainedOutcome rained_outcome_of(pipeline::FlowEngine& e) {
  RainedOutcome o{e.balance(), e.save_state(), e.depth_on_dem()};
  o.state.shallow.particles = canonical(o.state.shallow.particles);
  return o;
}

std::string first_difference(const RainedOutcome& a, const RainedOutcome& b) {
  const pipeline::WaterBalance &p = a.balance, &q = b.balance;
  if (p.rain_delivered != q.rain_delivered || p.rain_in_flight != q.rain_in_flight || p.rain_outside != q.rain_outside)
    return "the rain's totals (delivered " + std::to_string(physics::to_m3(p.rain_delivered)) + " vs " +
           std::to_string(physics::to_m3(q.rain_delivered)) + " m3)";
  if (p.matrix_remainder != q.matrix_remainder) return "the rain waiting in the matrix";
  if (p.held != q.held || p.outflow != q.outflow) return "held or outflow";
  const rain::RainState &r = a.state.rain, &s = b.state.rain;
  if (!same_bits(r.drops.x, s.drops.x) || !same_bits(r.drops.y, s.drops.y) || !same_bits(r.drops.z, s.drops.z) ||
      !same_bits(r.drops.vz, s.drops.vz) || !same_bits(r.drops.carried, s.drops.carried))
    return "the drops";
  if (!same_bits(r.matrix.volume.data, s.matrix.volume.data) || !same_bits(r.matrix.hits.data, s.matrix.hits.data))
    return "the precipitation matrix";
  if (r.hits != s.hits || r.outside != s.outside || r.drained != s.drained) return "the rain's counters";
  if (a.state.shallow_births != b.state.shallow_births) return "births";
  if (const std::string d = first_difference(a.state.shallow.particles, b.state.shallow.particles); !d.empty()) return d;
  if (!same_bits(a.depth.data, b.depth.data)) return "depth map";
  return "";
}

TEST(Decomposition, RainSplitOverTheRanksIsTheOneRankRunBitForBit) {
  // Each rank steps its share of the drops; the matrix is merged at the flow's catch-ups. The drops,
  // the matrix, the births, the particles and the balance equal one rank's with all the drops; a state
  // saved on these ranks continues on these ranks and on one rank as if never stopped.
  const terrain::Terrain t = shaped_terrain(24, 48, 1.0, valley_bed);
  const std::shared_ptr<parallel::Comm> world = parallel::world();
  auto many = rained_valley(t, world);
  run_to(*many, 120.0);
  const pipeline::EngineState saved = many->save_state();
  run_to(*many, 300.0);
  const RainedOutcome straight = rained_outcome_of(*many);
  EXPECT_TRUE(straight.balance.closes()) << straight.balance.error_m3() << " m3";
  auto again = rained_valley(t, world);
  again->restore_state(saved);
  run_to(*again, 300.0);
  const RainedOutcome resumed = rained_outcome_of(*again);
  if (world->rank() != 0) return;
  const double rain_m3 = 150.0 / 3.6e6 * 200.0 * 24 * 48;
  std::printf("%d rank(s), rain split: %.6f m3 delivered of %.6f, %.6f waiting, %.6f held, %.6f out, %zu particles\n", world->size(),
              physics::to_m3(straight.balance.rain_delivered), rain_m3, physics::to_m3(straight.balance.matrix_remainder),
              physics::to_m3(straight.balance.held), physics::to_m3(straight.balance.outflow), straight.state.shallow.particles.size());
  EXPECT_NEAR(physics::to_m3(straight.balance.rain_delivered + straight.balance.rain_outside), rain_m3, 1e-6 * rain_m3)
      << "the storm's whole volume came down by 300 s, counted once over the ranks";
  EXPECT_GT(straight.state.shallow.particles.size(), 50u);
  EXPECT_GT(straight.balance.outflow, 0u);
  EXPECT_EQ(first_difference(resumed, straight), "") << "saved and restored on " << world->size() << " ranks";
  auto alone = rained_valley(t, parallel::local_comm());
  run_to(*alone, 300.0);
  EXPECT_EQ(first_difference(rained_outcome_of(*alone), straight), "") << "on " << world->size() << " ranks against one";
  auto alone_resumed = rained_valley(t, parallel::local_comm());
  alone_resumed->restore_state(saved);
  run_to(*alone_resumed, 300.0);
  EXPECT_EQ(first_difference(rained_outcome_of(*alone_resumed), straight), "")
      << "saved on " << world->size() << " ranks, restored on one";
}

}  // namespace
}  // namespace rainflood

int main(int argc, char** argv) {
  rainflood::parallel::mpi_start(&argc, &argv);
  rainflood::backends::use_gpu_of_this_rank();  // a rank per GPU, as `rainflood run` chooses it
  ::testing::InitGoogleTest(&argc, argv);
  // Only rank 0 prints the results; the others' failures still fail the run through their exit code.
  if (rainflood::parallel::world()->rank() != 0) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  const int rc = RUN_ALL_TESTS();
  rainflood::parallel::mpi_stop();
  return rc;
}
