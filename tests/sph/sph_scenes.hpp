#pragma once
// Analytic scenes for the SPH tests: bowls and flat beds, lattices of particles, settling loops.
#include <functional>

#include "sph/solver.hpp"
#include "terrain/terrain.hpp"

namespace rainflood::test_support {

/// n x n cells of `cell` metres; elevation z(x, y) at the cell centres (local metres).
terrain::Terrain shaped_terrain(int nx, int ny, double cell, const std::function<double(double, double)>& z);

/// The test solvers' settings: spacing s, water up to `depth` m deep, closed walls, no friction.
sph::SphConfig test_config(double spacing, double depth);

/// Particles on a cubic lattice of spacing s in the solver frame, over x in [x0, x1), y in [y0, y1),
/// from the bed up to `level` (above the solver datum).
sph::ParticleBatch fill_lattice(const terrain::Terrain& t, double datum, double s, double level, double x0, double x1,
                                double y0, double y1);

/// Steps the solver at its stable step until `t_end` [s].
void run_solver(sph::Solver& solver, double t_end, double max_dt = 0.01);

/// Highest particle top (z + s/2, solver frame) per column of `cell` metres, -inf where empty.
std::vector<double> column_tops(const sph::ParticleSnapshot& s, double spacing, double cell, double width, double height,
                                int& columns_x);

/// The furthest x beyond x_from where the water of a quasi-2-D dam break (channel `width` m wide along
/// x) is still `depth` deep: the depth of each bin of `bin` m is its particle volume over the bin's
/// area (robust: it does not hang on single particles), and the crossing is interpolated.
double depth_front(const sph::ParticleSnapshot& snap, double x_from, double spacing, double width, double bin, double depth);

/// Ritter's dry-bed dam break (reservoir depth H): where its depth falls to alpha H, at
/// x = (2 - 3 sqrt(alpha)) sqrt(g H) t downstream of the dam. With a reservoir of length L behind a
/// wall, the wave reflected from the wall reaches only x = 2 c0 t - 3 L (c0 t / L)^(1/3), so the
/// profile beyond that is still Ritter's: `valid` says whether the returned point is.
double ritter_depth_front(double alpha, double H, double t, double L, bool& valid);

}  // namespace rainflood::test_support
