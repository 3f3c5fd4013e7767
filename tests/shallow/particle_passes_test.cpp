// The CPU solver with its depth, force and kick-drift passes handed to another executor through host
// buffers (shallow/particle_passes.hpp), as a rank per GPU runs them: here the host mirror of that
// contract (mirror_passes.hpp), which keeps its own copy of the particles between the passes, as a
// device does. The run must be the solver's own, bit for bit; the GPU's version of these checks is in
// shallow_gpu_parity_test.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "core/error.hpp"
#include "shallow/mirror_passes.hpp"
#include "shallow/shallow_scenes.hpp"

using namespace rainflood;

namespace {

using physics::VolumeCount;
using test_support::same_bits;

TEST(ParticlePasses, ThroughHostBuffersTheStepIsTheSolversOwnBitForBit) {
  const shallow::SolverState own = test_support::run_open_slope(nullptr, 300);
  const shallow::SolverState mirrored = test_support::run_open_slope(test_support::make_mirror_passes(), 300);
  std::printf("300 steps to t = %.2f s: %zu particles, %lld splits, %lld merges, outflow %.4f m3\n", own.time, own.particles.size(),
              static_cast<long long>(own.splits), static_cast<long long>(own.merges), physics::to_m3(own.outflow));
  ASSERT_GT(own.outflow, 0u) << "the scene reaches its open edge";
  ASSERT_GT(own.splits + own.merges, 0) << "the scene splits and merges";
  EXPECT_EQ(own.time, mirrored.time);
  EXPECT_EQ(own.outflow, mirrored.outflow);
  EXPECT_EQ(own.splits, mirrored.splits);
  EXPECT_EQ(own.merges, mirrored.merges);
  const shallow::Particles &p = own.particles, &q = mirrored.particles;
  ASSERT_EQ(p.size(), q.size());
  EXPECT_TRUE(same_bits(p.x, q.x) && same_bits(p.y, q.y)) << "positions";
  EXPECT_TRUE(same_bits(p.u, q.u) && same_bits(p.v, q.v)) << "velocities";
  EXPECT_TRUE(same_bits(p.d, q.d) && same_bits(p.h, q.h)) << "depths and smoothing lengths";
  EXPECT_TRUE(same_bits(p.volume, q.volume)) << "volumes";
  EXPECT_TRUE(same_bits(own.ax, mirrored.ax) && same_bits(own.ay, mirrored.ay)) << "accelerations";
}

TEST(ParticlePasses, TheMirrorRefusesParticlesChangedBetweenThePasses) {
  // The guard the test above relies on: a solver that moved a particle between the depth and the force
  // pass would step stale copies on a device.
  const terrain::Terrain t = test_support::open_slope();
  auto passes = test_support::make_mirror_passes();
  const shallow::SolverConstants k = shallow::solver_constants(t, shallow::ShallowConfig{});
  std::vector<float> bed(t.elevation.data), x{5.5f}, y{5.5f}, u{0}, v{0}, d{0.1f}, h{1.3f}, area{1}, ax{0}, ay{0};
  std::vector<std::uint8_t> near(t.valid.size(), 0);
  std::vector<VolumeCount> volume{static_cast<VolumeCount>(0.1 / physics::k_volume_unit_m3)};
  passes->bind({bed.data(), t.valid.data.data(), near.data(), nullptr, t.nx(), t.ny(), 1.0f, 1.0f, true, true}, k.params);
  const physics::ShallowParticlesView p{x.data(), y.data(), u.data(), v.data(), d.data(), h.data(), area.data(), ax.data(), ay.data(), volume.data(), 1};
  const std::vector<std::uint32_t> start{0, 1};
  const std::vector<float> cell_h{1.3f};
  const physics::ShallowNeighbours nb{start.data(), cell_h.data(), 40.0f, 1, 1, 40.0f, 20.0f};
  const physics::ShallowPassParams pp{k.lattice_norm, k.separating_share, 40.0f, k.h_max};
  passes->depth(p, nb, pp);
  EXPECT_NO_THROW(passes->force(p, nb, pp));
  x[0] += 0.25f;
  EXPECT_THROW(passes->kick_drift(p, 0.1f, std::vector<std::uint8_t>(1).data(), std::vector<std::uint8_t>(1).data()), Error);
}

}  // namespace
