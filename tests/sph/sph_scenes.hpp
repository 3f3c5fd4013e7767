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

/// The front of a quasi-2-D dam break (channel `width` m wide along x) by volume: the x beyond which
/// the water amounts to `volume_per_width` [m^2] (m^3 per metre of width). A sum over hundreds of
/// particles, so it does not hang on single particles or on the noise of a depth per bin.
double volume_front(const sph::ParticleSnapshot& snap, double spacing, double width, double volume_per_width);

/// Ritter's dry-bed dam break (reservoir depth H) at t: the point where the depth is alpha H,
/// x = (2 - 3 sqrt(alpha)) sqrt(g H) t downstream of the dam, and the water beyond it,
/// t (3 sqrt(alpha) c0)^3 / (27 g) per metre of width. With a reservoir of length L behind a wall,
/// the wave reflected from the wall reaches only x = 2 c0 t - 3 L (c0 t / L)^(1/3); beyond that the
/// solution is still Ritter's, and `valid` says whether the point lies there.
struct RitterFront {
  double x;                 ///< [m from the dam]
  double volume_per_width;  ///< [m^2] downstream of x
  bool valid;
};
RitterFront ritter_front(double alpha, double H, double t, double L);

}  // namespace rainflood::test_support
