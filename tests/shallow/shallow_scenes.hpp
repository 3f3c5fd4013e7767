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

/// The bed the solver sees at (x, y): bilinear through the cell centres.
double bed_at(const terrain::Terrain& t, double x, double y);

/// The bed at (x, y) smoothed by the kernel of smoothing length h (physics::smoothed_bed): a
/// particle's surface is its depth plus this.
double smoothed_bed_at(const terrain::Terrain& t, double x, double y, double h);

}  // namespace rainflood::test_support
