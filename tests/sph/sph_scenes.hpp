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

}  // namespace rainflood::test_support
