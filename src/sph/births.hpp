#pragma once
// Where new SPH particles start: on the water (or the terrain) of their cell, at distinct positions.
#include <cstdint>

#include "core/grid.hpp"
#include "physics/sph_particle.hpp"
#include "sph/solver.hpp"

namespace rainflood::sph {

/// Positions for births(ix, iy) new particles per terrain cell (paper eq. 22, from the precipitation
/// matrix). The k-th birth of a cell takes the k-th slot of a stratified m x m pattern (m = cell size / s)
/// in a random order, with a random offset of up to s/4, one layer of s higher for every m^2 births,
/// and starts on top of the water already there (column_top) or on the bed.
/// @param bed bed elevations above the solver datum [m]; @param column_top absolute [m], NaN = dry
/// @param datum solver datum [m]; @param seed, step key the Philox draws (deterministic)
/// The bed alone (no validity, no water) as the shared birth functions read it.
physics::BedView plain_bed(const core::Grid<float>& bed, double dx, double dy);

ParticleBatch place_births(const core::Grid<std::uint32_t>& births, const core::Grid<float>& bed,
                           const core::Grid<float>& column_top, double datum, double dx, double dy, double spacing,
                           std::uint64_t seed, std::uint32_t step);

}  // namespace rainflood::sph
