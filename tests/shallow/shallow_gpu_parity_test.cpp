// The CUDA backend of the shallow-water engine against the CPU backend on the analytic scenes of
// shallow_physics_test.cpp: the same volumes exactly (integer counts, closed and open), the first step
// equal to float rounding (the passes are the same functions, in the same neighbour order), depths
// after many steps within stated tolerances (the merge is a parallel matching on the GPU, a serial
// pass on the CPU: docs/shallow.md), the GPU run deterministic and its checkpoint bit for bit.
// Skipped where there is no GPU.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "backends/backend.hpp"
#if RAINFLOOD_HAS_CUDA
#include "kernels/cuda_backend.hpp"
#endif
#include "shallow/mirror_passes.hpp"
#include "shallow/shallow_scenes.hpp"

using namespace rainflood;
using test_support::bed_at;
using test_support::closed_config;
using test_support::fill_to_surface;
using test_support::run_until;
using test_support::shaped_terrain;

namespace {

constexpr double g = 9.81;

std::unique_ptr<shallow::Solver> gpu_solver(const terrain::Terrain& t, const shallow::ShallowConfig& c) {
  if (!backends::gpu_status().device_present) return nullptr;
  std::string chosen;
  return backends::make_shallow_solver(backends::Backend::Cuda, t, c, chosen);
}

#define SKIP_WITHOUT_GPU(solver) \
  if (!(solver)) GTEST_SKIP() << "no GPU here (" << backends::gpu_status().detail << "): the CUDA shallow-water backend is tested on the GPU machine"

/// sum |a - b| / sum |a| over the cells, and the largest |a - b| [m].
struct MapDifference {
  double relative_l1 = 0, largest = 0;
};
MapDifference compare(const core::Grid<float>& a, const core::Grid<float>& b) {
  double diff = 0, norm = 0;
  MapDifference m;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double d = std::fabs(static_cast<double>(a.data[k]) - b.data[k]);
    diff += d;
    norm += std::fabs(static_cast<double>(a.data[k]));
    m.largest = std::max(m.largest, d);
  }
  m.relative_l1 = norm > 0 ? diff / norm : diff;
  return m;
}

/// The lake of ShallowLake.AtRest...: bumps of 0.2 m, an island out of 1 m of water, n = 0.03.
struct LakeScene {
  terrain::Terrain t = shaped_terrain(30, 30, 2.0, [](double x, double y) {
    return 0.2 * std::sin(x / 6.0) * std::cos(y / 8.0) + 1.5 * std::exp(-((x - 30) * (x - 30) + (y - 30) * (y - 30)) / 80.0);
  });
  shallow::ShallowConfig cfg = [] {
    auto c = closed_config();
    c.manning_n = 0.03;
    return c;
  }();
  shallow::Particles water = fill_to_surface(t, 2.0, [](double, double) { return 1.0; });
};

}  // namespace

TEST(ShallowGpuParity, TheFirstStepIsTheCpusToRounding) {
  // The lake without its island: no thin shore particles, so no merge (the one pass whose order
  // differs between the backends) in the first step.
  LakeScene scene;
  scene.t = shaped_terrain(30, 30, 2.0, [](double x, double y) { return 0.2 * std::sin(x / 6.0) * std::cos(y / 8.0); });
  scene.water = fill_to_surface(scene.t, 2.0, [](double, double) { return 1.0; });
  auto gpu = gpu_solver(scene.t, scene.cfg);
  SKIP_WITHOUT_GPU(gpu);
  auto cpu = shallow::make_cpu_solver(scene.t, scene.cfg);
  cpu->add_particles(scene.water);
  gpu->add_particles(scene.water);
  EXPECT_EQ(gpu->stable_dt(), cpu->stable_dt());
  cpu->step(0.05);
  gpu->step(0.05);
  const auto& a = cpu->particles();
  const auto& b = gpu->particles();
  ASSERT_EQ(a.size(), b.size()) << "no split or merge in a lake one particle per cell";
  EXPECT_EQ(a.volume, b.volume) << "the same particles in the same sorted order";
  double dx = 0, du = 0, dd = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    dx = std::max({dx, std::fabs(static_cast<double>(a.x[i]) - b.x[i]), std::fabs(static_cast<double>(a.y[i]) - b.y[i])});
    du = std::max({du, std::fabs(static_cast<double>(a.u[i]) - b.u[i]), std::fabs(static_cast<double>(a.v[i]) - b.v[i])});
    dd = std::max(dd, static_cast<double>(std::fabs(a.d[i] - b.d[i])));
  }
  std::printf("first step: largest differences %.3g m in position, %.3g m/s in velocity, %.3g m in depth\n", dx, du, dd);
  EXPECT_LT(dd, 1e-5) << "depth by summation in the same order: rounding only";
  EXPECT_LT(du, 1e-5);
  EXPECT_LT(dx, 1e-4) << "a few float ulps of a position 60 m from the origin";
  const MapDifference m = compare(cpu->depth_map(), gpu->depth_map());
  EXPECT_LT(m.largest, 1e-5) << "the depth map's splat: the same gather";
}

TEST(ShallowGpuParity, ALakeAtRestStaysAsNearRestAsOnTheCpu) {
  LakeScene scene;
  auto gpu = gpu_solver(scene.t, scene.cfg);
  SKIP_WITHOUT_GPU(gpu);
  auto cpu = shallow::make_cpu_solver(scene.t, scene.cfg);
  cpu->add_particles(scene.water);
  gpu->add_particles(scene.water);
  const physics::VolumeTotal start = cpu->held();
  // An hour, as ShallowLake.AtRestOverABumpyBedWithAnIslandStaysAtRest runs the CPU: at 600 s neither backend has
  // settled (the first run on a GPU, an H200 on 2026-12-19, found 0.022 m/s on the CPU, 0.065 on the GPU).
  run_until(*cpu, 3600.0);
  run_until(*gpu, 3600.0);
  auto largest_speed = [](shallow::Solver& s) {
    double v = 0;
    const auto& p = s.particles();
    for (std::size_t i = 0; i < p.size(); ++i) v = std::max(v, std::hypot(static_cast<double>(p.u[i]), static_cast<double>(p.v[i])));
    return v;
  };
  const double vc = largest_speed(*cpu), vg = largest_speed(*gpu);
  const MapDifference m = compare(cpu->depth_map(), gpu->depth_map());
  std::printf("lake at rest, 3600 s: largest speed CPU %.4f, GPU %.4f m/s; depth maps differ by %.3g (L1) and %.3g m at most\n", vc, vg,
              m.relative_l1, m.largest);
  EXPECT_EQ(gpu->held(), start);
  EXPECT_EQ(gpu->outflow(), physics::VolumeTotal{0});
  EXPECT_EQ(gpu->particles().total_volume(), start);
  EXPECT_LT(vc, 0.01) << "SHALLOW.md's goal, on the CPU";
  EXPECT_LT(vg, 0.01) << "SHALLOW.md's goal, as on the CPU";
  EXPECT_LT(m.relative_l1, 0.02);
}

TEST(ShallowGpuParity, RitterOnADryBedAsOnTheCpu) {
  const double h0 = 1.0, dam = 100.0, t_end = 8.0;
  const auto t = shaped_terrain(400, 8, 0.5, [](double, double) { return 0.0; });
  auto gpu = gpu_solver(t, closed_config());
  SKIP_WITHOUT_GPU(gpu);
  auto cpu = shallow::make_cpu_solver(t, closed_config());
  const auto water = fill_to_surface(t, 0.5, [&](double x, double) { return x < dam ? h0 : 0.0; });
  cpu->add_particles(water);
  gpu->add_particles(water);
  const physics::VolumeTotal start = cpu->held();
  run_until(*cpu, t_end);
  run_until(*gpu, t_end);
  auto front = [&](const core::Grid<float>& depth) {
    double f = dam;
    for (int ix = 0; ix < t.nx(); ++ix) {
      double d = 0;
      for (int iy = 0; iy < t.ny(); ++iy) d += depth.at(ix, iy);
      if (d / t.ny() > 0.005) f = std::max(f, (ix + 1) * t.dx);
    }
    return f;
  };
  const auto dc = cpu->depth_map(), dg = gpu->depth_map();
  const MapDifference m = compare(dc, dg);
  const double exact_front = dam + (2 * std::sqrt(g * h0) - std::sqrt(9 * g * 0.005)) * t_end;
  std::printf("Ritter: front CPU %.2f m, GPU %.2f m (Ritter %.2f); %lld / %lld particles; depth maps differ by %.3g (L1)\n", front(dc),
              front(dg), exact_front, static_cast<long long>(cpu->particle_count()), static_cast<long long>(gpu->particle_count()),
              m.relative_l1);
  EXPECT_EQ(gpu->held(), start);
  EXPECT_EQ(gpu->particles().total_volume(), start);
  EXPECT_LT(std::fabs(front(dg) - exact_front), 2 * 1.3 * 0.5) << "the front within 2 h of Ritter's";
  EXPECT_LT(m.relative_l1, 0.03);
}

TEST(ShallowGpuParity, RainOnASlopeWithAnOpenOutletBalancesExactly) {
  // The kinematic-wave plane of ShallowRain (100 m at S = 0.01, n = 0.03, 50 mm/h, open nodata foot),
  // 600 s of rain as mass on both backends: rain in = held + outflow to the count on each, and the
  // outflows within 5 % of each other.
  const double L = 100, S = 0.01, R = 0.05 / 3600;
  auto t = shaped_terrain(101, 10, 1.0, [&](double x, double) { return S * (L - x); });
  for (int iy = 0; iy < t.ny(); ++iy) t.valid.at(100, iy) = 0;
  auto cfg = closed_config();
  cfg.manning_n = 0.03;
  cfg.nodata_open = true;
  auto gpu = gpu_solver(t, cfg);
  SKIP_WITHOUT_GPU(gpu);
  auto cpu = shallow::make_cpu_solver(t, cfg);
  physics::VolumeTotal rained = 0;
  core::Grid<physics::VolumeCount> rain(t.nx(), t.ny(), 0);
  const auto per_second = static_cast<physics::VolumeCount>(R / physics::k_volume_unit_m3);
  for (int iy = 0; iy < t.ny(); ++iy)
    for (int ix = 0; ix < 100; ++ix) rain.at(ix, iy) = per_second;
  for (int k = 0; k < 600; ++k) {
    for (shallow::Solver* s : {cpu.get(), gpu.get()}) {
      (void)s->wet_cells();
      s->add_cell_volume(rain);
      const double end = k + 1.0;
      while (s->time() < end - 1e-9) s->step(std::min(s->stable_dt(), end - s->time()));
    }
    rained += static_cast<physics::VolumeTotal>(per_second) * 1000;
  }
  const double oc = physics::to_m3(cpu->outflow()), og = physics::to_m3(gpu->outflow());
  const MapDifference m = compare(cpu->depth_map(), gpu->depth_map());
  std::printf("rain on a slope, 600 s: outflow CPU %.4f m3, GPU %.4f m3; %lld / %lld particles; depth maps differ by %.3g (L1)\n", oc, og,
              static_cast<long long>(cpu->particle_count()), static_cast<long long>(gpu->particle_count()), m.relative_l1);
  EXPECT_EQ(cpu->held() + cpu->outflow(), rained);
  EXPECT_EQ(gpu->held() + gpu->outflow(), rained);
  EXPECT_EQ(gpu->particles().total_volume(), gpu->held());
  EXPECT_GT(og, 0.0);
  EXPECT_NEAR(og, oc, 0.05 * oc);
  EXPECT_LT(m.relative_l1, 0.1);
}

TEST(ShallowGpuParity, ThackerAfterOnePeriodAsOnTheCpu) {
  const double a = 3000, h0 = 10, zeta = 1500, c = 6000;
  const double omega = std::sqrt(2 * g * h0) / a, period = 2 * 3.14159265358979 / omega;
  const auto t = shaped_terrain(120, 120, 100.0, [&](double x, double y) {
    const double r2 = (x - c) * (x - c) + (y - c) * (y - c);
    return -h0 * (1 - r2 / (a * a));
  });
  auto gpu = gpu_solver(t, closed_config());
  SKIP_WITHOUT_GPU(gpu);
  auto surface = [&](double x, double y, double time) {
    return zeta * h0 / (a * a) * (2 * (x - c) * std::cos(omega * time) + 2 * (y - c) * std::sin(omega * time) - zeta);
  };
  shallow::Particles p = fill_to_surface(t, 100.0, [&](double x, double y) { return surface(x, y, 0); });
  for (auto& v : p.v) v = static_cast<float>(zeta * omega);
  gpu->add_particles(p);
  const physics::VolumeTotal start = gpu->held();
  run_until(*gpu, period);
  double sq = 0;
  int n = 0;
  const auto& q = gpu->particles();
  for (std::size_t i = 0; i < q.size(); ++i) {
    if (q.d[i] < 0.1 * h0) continue;
    const double e = q.d[i] + bed_at(t, q.x[i], q.y[i]) - surface(q.x[i], q.y[i], period);
    sq += e * e;
    ++n;
  }
  const double rms = std::sqrt(sq / n);
  std::printf("Thacker on the GPU: RMS surface error %.3f m (%.2f %% of h0)\n", rms, 100 * rms / h0);
  EXPECT_EQ(gpu->held(), start);
  EXPECT_LT(rms / h0, 0.03) << "the CPU test's bound";
}

TEST(ShallowGpuParity, TheGpuRunIsDeterministicAndResumesBitForBit) {
  const auto t = shaped_terrain(200, 8, 0.5, [](double x, double) { return 0.01 * (100 - x); });
  auto cfg = closed_config();
  cfg.manning_n = 0.03;
  auto whole = gpu_solver(t, cfg);
  SKIP_WITHOUT_GPU(whole);
  const auto water = fill_to_surface(t, 0.5, [](double x, double) { return x < 30 ? 1.5 : 0.0; });
  whole->add_particles(water);
  for (int k = 0; k < 200; ++k) whole->step(0.02);
  auto again = gpu_solver(t, cfg);
  again->add_particles(water);
  for (int k = 0; k < 200; ++k) again->step(0.02);
  auto first = gpu_solver(t, cfg);
  first->add_particles(water);
  for (int k = 0; k < 100; ++k) first->step(0.02);
  const shallow::SolverState saved = first->save_state();
  auto second = gpu_solver(t, cfg);
  second->restore_state(saved);
  for (int k = 0; k < 100; ++k) second->step(0.02);
  const auto a = whole->particles();
  for (shallow::Solver* s : {again.get(), second.get()}) {
    const auto& b = s->particles();
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(a.x, b.x);
    EXPECT_EQ(a.u, b.u);
    EXPECT_EQ(a.volume, b.volume);
  }
}

TEST(ShallowGpuParity, SplittingAndMergingKeepVolumeAndMomentum) {
  const auto t = shaped_terrain(60, 60, 1.0, [](double, double) { return 0.0; });
  auto gpu = gpu_solver(t, closed_config());
  SKIP_WITHOUT_GPU(gpu);
  shallow::Particles p = fill_to_surface(t, 3.0, [](double, double) { return 0.02; },
                                         [](double x, double y) { return x < 30 && y > 10 && y < 50; });
  shallow::Particles crowd = fill_to_surface(t, 0.25, [](double, double) { return 0.3; },
                                             [](double x, double y) { return x > 40 && x < 44 && y > 28 && y < 32; });
  for (std::size_t i = 0; i < crowd.size(); ++i) p.push(crowd.x[i], crowd.y[i], crowd.volume[i], 0.5f, -0.25f);
  gpu->add_particles(p);
  auto momentum = [&](double& mx, double& my) {
    mx = my = 0;
    const auto& q = gpu->particles();
    for (std::size_t i = 0; i < q.size(); ++i) {
      mx += static_cast<double>(q.volume[i]) * q.u[i];
      my += static_cast<double>(q.volume[i]) * q.v[i];
    }
  };
  double mx0 = 0, my0 = 0, mx1 = 0, my1 = 0;
  momentum(mx0, my0);
  const physics::VolumeTotal start = gpu->held();
  for (int k = 0; k < 3; ++k) gpu->step(1e-4);
  momentum(mx1, my1);
  std::printf("split and merge on the GPU: %lld splits, %lld merges\n", static_cast<long long>(gpu->splits()),
              static_cast<long long>(gpu->merges()));
  EXPECT_GT(gpu->splits(), 0);
  EXPECT_GT(gpu->merges(), 0);
  EXPECT_EQ(gpu->particles().total_volume(), start);
  EXPECT_EQ(gpu->held(), start);
  EXPECT_NEAR(mx1, mx0, 1e-4 * std::fabs(mx0));
  EXPECT_NEAR(my1, my0, 1e-4 * std::fabs(my0));
}

// --- a rank per GPU: the CPU solver with its depth, force and kick-drift passes on the GPU ----------
#if RAINFLOOD_HAS_CUDA
TEST(CudaParticlePasses, StepTheCpuSolversParticlesAsItsOwnThreadsDo) {
  // The passes are the same functions on the same sorted particles, without fused multiply-adds: the
  // first step is the CPU's to float rounding (cbrtf in the friction is the one function that may round
  // apart); after 300 steps with rain, splits, merges and outflow the water is the CPU's to the count,
  // and two GPU runs are the same to the bit.
  if (!backends::gpu_status().device_present) GTEST_SKIP() << "no GPU: " << backends::gpu_status().detail;
  const shallow::SolverState cpu1 = test_support::run_open_slope(nullptr, 1);
  const shallow::SolverState gpu1 = test_support::run_open_slope(cuda::make_cuda_particle_passes(), 1);
  ASSERT_EQ(cpu1.particles.size(), gpu1.particles.size());
  double dx = 0, du = 0;
  for (std::size_t i = 0; i < cpu1.particles.size(); ++i) {
    dx = std::max({dx, std::fabs(double(cpu1.particles.x[i]) - gpu1.particles.x[i]), std::fabs(double(cpu1.particles.y[i]) - gpu1.particles.y[i])});
    du = std::max({du, std::fabs(double(cpu1.particles.u[i]) - gpu1.particles.u[i]), std::fabs(double(cpu1.particles.v[i]) - gpu1.particles.v[i])});
  }
  std::printf("one step, cuda passes against the cpu's: positions within %.3g m, velocities within %.3g m/s\n", dx, du);
  EXPECT_LT(dx, 1e-5);
  EXPECT_LT(du, 1e-4);
  const shallow::SolverState cpu = test_support::run_open_slope(nullptr, 300);
  const shallow::SolverState gpu = test_support::run_open_slope(cuda::make_cuda_particle_passes(), 300);
  const shallow::SolverState again = test_support::run_open_slope(cuda::make_cuda_particle_passes(), 300);
  std::printf("300 steps: cpu %zu particles, %.4f m3 out; cuda passes %zu particles, %.4f m3 out\n", cpu.particles.size(),
              physics::to_m3(cpu.outflow), gpu.particles.size(), physics::to_m3(gpu.outflow));
  EXPECT_EQ(cpu.particles.total_volume() + cpu.outflow, gpu.particles.total_volume() + gpu.outflow) << "the water, to the count";
  EXPECT_NEAR(physics::to_m3(gpu.outflow), physics::to_m3(cpu.outflow), 0.02 * physics::to_m3(cpu.outflow));
  EXPECT_EQ(gpu.particles.x, again.particles.x);
  EXPECT_EQ(gpu.particles.u, again.particles.u);
  EXPECT_EQ(gpu.particles.volume, again.particles.volume);
}
#endif
