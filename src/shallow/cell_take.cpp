// Infiltration from the particles (shallow_solver.hpp, take_from_cells): each DEM cell gives the soil
// up to its limit of the water the depth map puts on it, from the particles whose centres lie in it, or
// else from the nearest particle (whose kernel spread the water there).
#include <algorithm>
#include <cmath>
#include <limits>

#include "shallow/shallow_solver.hpp"

namespace rainflood::shallow {

using physics::VolumeCount;
using physics::VolumeTotal;

namespace {
constexpr int k_reach_cells = 3;  ///< a cell without a particle centre looks this far for the nearest one
constexpr std::uint32_t k_none = std::numeric_limits<std::uint32_t>::max();
}  // namespace

core::Grid<VolumeCount> take_from_cells(SolverState& s, const core::Grid<VolumeCount>& limit, const core::Grid<float>& depth, float dx,
                                        float dy) {
  Particles& p = s.particles;
  const std::size_t n = p.size();
  const int nx = limit.nx, ny = limit.ny;
  s.ax.resize(n, 0.0f);
  s.ay.resize(n, 0.0f);
  // The particles of each cell, in their order (a counting sort).
  std::vector<std::uint32_t> start(limit.size() + 1, 0), order(n);
  std::vector<std::size_t> cell(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int ix = std::clamp(static_cast<int>(std::floor(p.x[i] / dx)), 0, nx - 1);
    const int iy = std::clamp(static_cast<int>(std::floor(p.y[i] / dy)), 0, ny - 1);
    cell[i] = limit.index(ix, iy);
    ++start[cell[i] + 1];
  }
  for (std::size_t c = 0; c < limit.size(); ++c) start[c + 1] += start[c];
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[fill[cell[i]]++] = static_cast<std::uint32_t>(i);
  }
  const double counts_per_m = static_cast<double>(dx) * dy / physics::k_volume_unit_m3;
  std::vector<VolumeCount> left(p.volume.begin(), p.volume.end());  // what each particle can still give
  core::Grid<VolumeCount> taken(nx, ny, 0);
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix) {
      const std::size_t c = limit.index(ix, iy);
      if (limit.data[c] == 0 || !(depth.data[c] > 0)) continue;
      // The water standing on the cell, as the depth map has it, and what the soil asks of it.
      const auto water = static_cast<VolumeCount>(std::min(1e18, std::floor(static_cast<double>(depth.data[c]) * counts_per_m)));
      VolumeCount want = std::min(limit.data[c], water);
      if (want == 0) continue;
      if (start[c + 1] > start[c]) {
        // Its own particles, in shares of what they hold (the rounding's rest from the first in order).
        VolumeTotal have = 0;
        for (std::uint32_t k = start[c]; k < start[c + 1]; ++k) have += left[order[k]];
        want = static_cast<VolumeCount>(std::min<VolumeTotal>(want, have));
        VolumeCount given = 0;
        for (std::uint32_t k = start[c]; k < start[c + 1] && have > 0; ++k) {
          const std::uint32_t i = order[k];
          const auto share = static_cast<VolumeCount>(static_cast<VolumeTotal>(want) * left[i] / have);
          left[i] -= share;
          given += share;
        }
        for (std::uint32_t k = start[c]; k < start[c + 1] && given < want; ++k) {
          const std::uint32_t i = order[k];
          const VolumeCount extra = std::min(want - given, left[i]);
          left[i] -= extra;
          given += extra;
        }
        taken.data[c] = given;
        continue;
      }
      // No centre in the cell: the nearest particle within reach (ties to the lower index).
      const float cx = (static_cast<float>(ix) + 0.5f) * dx, cy = (static_cast<float>(iy) + 0.5f) * dy;
      std::uint32_t best = k_none;
      float best_d2 = std::numeric_limits<float>::infinity();
      for (int jy = std::max(0, iy - k_reach_cells); jy <= std::min(ny - 1, iy + k_reach_cells); ++jy)
        for (int jx = std::max(0, ix - k_reach_cells); jx <= std::min(nx - 1, ix + k_reach_cells); ++jx) {
          const std::size_t cj = limit.index(jx, jy);
          for (std::uint32_t k = start[cj]; k < start[cj + 1]; ++k) {
            const std::uint32_t i = order[k];
            if (left[i] == 0) continue;
            const float d2 = (p.x[i] - cx) * (p.x[i] - cx) + (p.y[i] - cy) * (p.y[i] - cy);
            if (d2 < best_d2 || (d2 == best_d2 && i < best)) {
              best_d2 = d2;
              best = i;
            }
          }
        }
      if (best == k_none) continue;
      const VolumeCount give = std::min(want, left[best]);
      left[best] -= give;
      taken.data[c] = give;
    }
  // The columns lose water at their own speed (no momentum change per unit mass); their depth falls
  // with their volume until the next depth pass. Emptied particles go, the others keep their order.
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (left[i] != p.volume[i]) {
      if (left[i] == 0) continue;
      p.d[i] = static_cast<float>(p.d[i] * (static_cast<double>(left[i]) / static_cast<double>(p.volume[i])));
      p.volume[i] = left[i];
    }
    if (k != i) {
      p.x[k] = p.x[i];
      p.y[k] = p.y[i];
      p.u[k] = p.u[i];
      p.v[k] = p.v[i];
      p.d[k] = p.d[i];
      p.h[k] = p.h[i];
      p.volume[k] = p.volume[i];
      s.ax[k] = s.ax[i];
      s.ay[k] = s.ay[i];
    }
    ++k;
  }
  for (auto* a : {&p.x, &p.y, &p.u, &p.v, &p.d, &p.h, &s.ax, &s.ay}) a->resize(k);
  p.volume.resize(k);
  return taken;
}

}  // namespace rainflood::shallow
