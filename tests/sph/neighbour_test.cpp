// The hashed neighbour grid against brute force, both ways, on random clouds (with negative
// coordinates and enough particles that hash buckets are shared).
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "sph/neighbour_grid.hpp"

using namespace rainflood;

namespace {

struct Cloud {
  std::vector<float> x, y, z;
};

Cloud random_cloud(int n, float extent, unsigned seed, bool clustered) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<float> u(-0.3f * extent, extent);
  std::normal_distribution<float> blob(0.0f, 0.05f * extent);
  Cloud c;
  for (int i = 0; i < n; ++i) {
    float x = u(gen), y = u(gen), z = 0.2f * u(gen);
    if (clustered && i % 2) {  // half of them in a dense blob
      x = blob(gen);
      y = blob(gen);
      z = blob(gen);
    }
    c.x.push_back(x);
    c.y.push_back(y);
    c.z.push_back(z);
  }
  return c;
}

void check_against_brute_force(const Cloud& in, float h, int cells_per_h) {
  sph::NeighbourGrid grid;
  const auto n = static_cast<std::int64_t>(in.x.size());
  grid.build(in.x.data(), in.y.data(), in.z.data(), n, h, cells_per_h);
  const auto& order = grid.order();
  // Gather into the sorted order, as the solver does.
  Cloud s;
  for (auto k : order) {
    s.x.push_back(in.x[k]);
    s.y.push_back(in.y[k]);
    s.z.push_back(in.z[k]);
  }
  ASSERT_EQ(std::set<std::uint32_t>(order.begin(), order.end()).size(), order.size()) << "order is a permutation";
  physics::ParticleView v{s.x.data(), s.y.data(), s.z.data(), nullptr, nullptr, nullptr, nullptr, nullptr,
                          nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, n};
  const physics::NeighbourGridView g = grid.view();
  std::int64_t pairs = 0;
  for (std::int64_t i = 0; i < n; ++i) {
    std::vector<std::uint32_t> found;
    physics::for_each_neighbour(g, v, s.x[i], s.y[i], s.z[i], h * h,
                                [&](std::uint32_t j, float, float, float, float) { found.push_back(j); });
    std::vector<std::uint32_t> sorted = found;
    std::sort(sorted.begin(), sorted.end());
    ASSERT_EQ(std::unique(sorted.begin(), sorted.end()), sorted.end()) << "a neighbour was visited twice";
    std::vector<std::uint32_t> truth;
    for (std::int64_t j = 0; j < n; ++j) {
      const float dx = s.x[i] - s.x[j], dy = s.y[i] - s.y[j], dz = s.z[i] - s.z[j];
      if (dx * dx + dy * dy + dz * dz < h * h) truth.push_back(static_cast<std::uint32_t>(j));
    }
    // Both ways: every true neighbour found, every found one true.
    ASSERT_EQ(sorted, truth) << "particle " << i;
    pairs += static_cast<std::int64_t>(truth.size());
  }
  EXPECT_GT(pairs, 2 * n) << "the cloud must actually have neighbours";
}

}  // namespace

// Cells of h, h/2 and h/3: rows of 3, 5 and 7 cells, split at tile edges (negative coordinates too).
TEST(NeighbourGrid, MatchesBruteForceOnAUniformCloud) {
  for (int reach = 1; reach <= 3; ++reach) {
    SCOPED_TRACE(reach);
    check_against_brute_force(random_cloud(3000, 2.0f, 1, false), 0.1f, reach);
  }
}

TEST(NeighbourGrid, MatchesBruteForceOnAClusteredCloud) {
  for (int reach = 1; reach <= 3; ++reach) {
    SCOPED_TRACE(reach);
    check_against_brute_force(random_cloud(4000, 3.0f, 2, true), 0.08f, reach);
  }
}

TEST(NeighbourGrid, SortIsStableAndDeterministic) {
  const Cloud c = random_cloud(5000, 1.0f, 3, true);
  sph::NeighbourGrid a, b;
  a.build(c.x.data(), c.y.data(), c.z.data(), 5000, 0.05f);
  b.build(c.x.data(), c.y.data(), c.z.data(), 5000, 0.05f);
  EXPECT_EQ(a.order(), b.order());
  // Within a bucket, the original order is kept.
  const auto g = a.view();
  for (std::uint32_t bucket = 0; bucket <= g.table_mask; ++bucket)
    for (std::uint32_t k = g.bucket_offset[bucket] + 1; k < g.bucket_offset[bucket + 1]; ++k)
      ASSERT_LT(a.order()[k - 1], a.order()[k]);
}
