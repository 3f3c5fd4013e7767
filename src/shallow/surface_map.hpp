#pragma once
// The shallow-water engine's depth and speed maps on the DEM grid, drawn from the particles' water
// surfaces (docs/shallow.md, "The depth map"): a coarse particle in a lake gives a flat surface, and the
// map is that surface less the DEM's bed, cell by cell, on the cells its water can reach. The volume
// under the map equals the particles' volume (to rounding). The cost is in proportion to the cells the
// particles' kernels touch, not to the DEM: only those cells are read, written and cleared.
#include <cstdint>
#include <functional>
#include <vector>

#include "core/grid.hpp"
#include "physics/shallow_passes.hpp"

namespace rainflood::shallow {

class SurfaceMap {
public:
  SurfaceMap(int nx, int ny);

  /// Redraws `depth` [m] and `speed` [m/s] (whole grids of the DEM's size; cells dry before and now are
  /// left at 0 without being visited) from the particles, in the order given (the sums are taken in that
  /// order, so the same order gives the same bits). eta [m]: each particle's water surface; splat_h_min
  /// [m]: the smallest smoothing length the kernel is drawn with (each particle with its own h, at least
  /// that: 0.6 h, at 0.36 of the cost, drew a coarse lake's surface 4 to 8 times less flat); cell_area
  /// [m^2] of a DEM cell.
  void draw(const physics::ShallowParticlesView& p, const physics::ShallowTerrainView& t, const float* eta, float splat_h_min,
            float cell_area, core::Grid<float>& depth, core::Grid<float>& speed);

  /// The largest depth [m] the map may give a cell as a multiple of the kernel-summed depth there: where
  /// a bed hole lies deeper than the water the particles carry over it, the surface alone would overfill it.
  static constexpr double k_depth_cap = 2.0;

private:
  int m_nx, m_ny;
  std::vector<double> m_sum_w;    ///< per cell: sum of V_j W_jc [m], 0 outside m_touched
  std::vector<double> m_sum_eta;  ///< per cell: sum of V_j W_jc eta_j [m^2]
  std::vector<double> m_sum_u;    ///< per cell: sum of V_j W_jc |u_j| [m^2/s]
  std::vector<std::uint8_t> m_fed; ///< per cell: 1 where a particle's centre lies
  std::vector<std::int32_t> m_label;  ///< per cell: its wet component, -1 none
  std::vector<std::int64_t> m_touched, m_wet, m_queue;
};

/// Over a grid of nx x ny cells of dx x dy [m], the largest field v on the cells listed in `members`
/// (all of which is_member(ix, iy) says are) with v_c <= value_c (the input), v_c <= v_o + slope x step
/// for a member neighbour o, and v_c <= floor + slope x step for a neighbour that is not a member (or
/// outside the grid), a step being the distance between the cells' centres over the 8 neighbours (within
/// 8 % of the straight line). `value` holds the input on the members and the result on return; other
/// cells are not touched. With value = a cap, floor = 0 and slope = 1 it is the distance to the nearest
/// non-member, capped.
void graded_minimum(int nx, int ny, float dx, float dy, const std::vector<std::int64_t>& members,
                    const std::function<bool(int, int)>& is_member, float slope, float floor, std::vector<float>& value);

}  // namespace rainflood::shallow
