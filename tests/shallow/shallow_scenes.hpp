#pragma once
// Analytic scenes for the shallow-water engine's tests and benchmark: water placed as particles one
// per `spacing`, and a stepping loop at the solver's stable step. Terrains: test_support::shaped_terrain
// (sph/sph_scenes.hpp), shared with the 3D engine's tests.
#include <cstring>
#include <functional>
#include <vector>

#include "shallow/shallow_solver.hpp"
#include "sph/sph_scenes.hpp"
#include "terrain/terrain.hpp"

namespace rainflood::test_support {

/// Closed walls, frictionless, the DEM cell as resolution: the analytic cases' settings.
shallow::ShallowConfig closed_config();

/// Water up to surface(x, y) [m, absolute] over the terrain, as particles on a lattice of `spacing`
/// m (cell centres of a finer grid), each holding (surface - bed) spacing^2, where that is > 0.
shallow::Particles fill_to_surface(const terrain::Terrain& t, double spacing,
                                   const std::function<double(double, double)>& surface,
                                   const std::function<bool(double, double)>& inside = {});

/// The same elements to the bit (floats by their bits: -0 is not 0, a NaN equals itself).
template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

/// Steps at the solver's stable step (at most max_dt) until t_end [s]; returns the steps taken.
long run_until(shallow::Solver& s, double t_end, double max_dt = 1.0);

/// Stoker's dam break, h0 upstream and h1 downstream of the dam on a flat frictionless bed: a
/// rarefaction, a plateau hm moving at um, and a bore at speed S into the still water. S from the shock
/// relations: hm = h1 (sqrt(1 + 8 S^2 / (g h1)) - 1) / 2, um = S (1 - h1 / hm) = 2 (c0 - cm).
struct StokerSolution {
  double h0, h1, S, hm, um, cm, c0, g;  ///< [m], [m/s], [m/s^2]
  /// The depth [m] at xi = (x - dam) / t [m/s].
  [[nodiscard]] double depth(double xi) const;
};
StokerSolution stoker_solution(double h0, double h1, double g = 9.81);
/// The L1 error, relative to the exact depths' sum, of the depth map's means over each column of cells
/// (`along`, written: one per column) against exact(x) [m] at the column centres x = (ix + 0.5) dx.
double column_mean_l1(const core::Grid<float>& depth, double dx, const std::function<double(double)>& exact, std::vector<double>& along);
/// Where the column means `along` (one per column of width dx [m], from x = 0) fall through `height`
/// [m], searched from the downstream end and interpolated between column centres; `fallback` if never.
double front_position(const std::vector<double>& along, double dx, double height, double fallback);

/// The bed the solver sees at (x, y): bilinear through the cell centres.
double bed_at(const terrain::Terrain& t, double x, double y);

/// The bed at (x, y) smoothed by the kernel of smoothing length h (physics::smoothed_bed): a
/// particle's surface is its depth plus this.
double smoothed_bed_at(const terrain::Terrain& t, double x, double y, double h);

}  // namespace rainflood::test_support
