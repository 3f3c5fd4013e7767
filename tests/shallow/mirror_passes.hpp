#pragma once
// A host stand-in for a device that runs the CPU solver's passes (shallow/particle_passes.hpp): it keeps
// its own copy of the particles from the depth pass to the kick and drift, as a GPU does, writes back
// only what each pass writes, and throws when the solver changed a particle between the passes. So the
// CPU tests check the contract the CUDA passes (kernels/shallow_cuda_passes.cu) rely on, on any machine.
#include <memory>

#include "shallow/particle_passes.hpp"
#include "shallow/shallow_solver.hpp"

namespace rainflood::test_support {

std::unique_ptr<shallow::ParticlePasses> make_mirror_passes();

/// A slope of 40 x 20 cells of 1 m falling 3 % to the east into an open edge, with a pond.
terrain::Terrain open_slope();
/// `steps` steps of the CPU solver (its passes on `passes`, or its own threads for null) on open_slope():
/// Manning friction, splitting and merging at 1 m, 1 m of water released on the upper third, 2 mm of
/// rain on every cell every 10 steps; the state at the end, with the split and merge counts.
shallow::SolverState run_open_slope(std::unique_ptr<shallow::ParticlePasses> passes, int steps);

}  // namespace rainflood::test_support
