#pragma once
// The per-particle passes of a CPU-solver step (depth, forces, kick and drift) run somewhere other than
// the solver's own threads: on a GPU, one rank per GPU (issue 22, docs/parallel.md; the CUDA
// implementation is kernels/shallow_cuda_passes.cu). The solver keeps the particles on the host with
// everything that talks to other ranks (the sort, the halo, the merge's matching, the split, the
// migration and the maps); only the three passes, which hold nearly all of a step's arithmetic, go to
// the device, over the same functions (physics/shallow_passes.hpp), in the same sorted order.
//
// The contract, per step, on the same particles in the same order:
//   depth(p, nb, pp)       reads every field of p and nb.start;  writes back p.d, p.h, p.area
//   force(p, nb, pp)       reads nb.cell_h (new since depth);     writes back p.ax, p.ay
//   kick_drift(p, dt, ..)  reads nothing new;                     writes back p.u, p.v, p.x, p.y and the flags
// An implementation may keep its own copy of the particles between the three calls of a step (a device
// does): the host must change nothing in p between them but what the passes wrote back.
#include <cstdint>
#include <memory>
#include <string>

#include "physics/shallow_passes.hpp"

namespace rainflood::shallow {

class ParticlePasses {
public:
  virtual ~ParticlePasses() = default;
  /// e.g. "cuda passes (NVIDIA H100 80GB HBM3, device 1 of 4)".
  [[nodiscard]] virtual std::string name() const = 0;
  /// The terrain's grids and the engine's parameters, once, before the first pass (host arrays).
  virtual void bind(const physics::ShallowTerrainView& terrain, const physics::ShallowParams& params) = 0;
  virtual void depth(const physics::ShallowParticlesView& p, const physics::ShallowNeighbours& nb, const physics::ShallowPassParams& pp) = 0;
  virtual void force(const physics::ShallowParticlesView& p, const physics::ShallowNeighbours& nb, const physics::ShallowPassParams& pp) = 0;
  /// leaving[i] = 1 where particle i crossed into an open edge or open nodata; not_finite[i] = 1 where
  /// its velocity or position is no longer finite.
  virtual void kick_drift(const physics::ShallowParticlesView& p, float dt, std::uint8_t* leaving, std::uint8_t* not_finite) = 0;
};

}  // namespace rainflood::shallow
