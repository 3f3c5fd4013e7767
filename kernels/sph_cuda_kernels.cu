// The SPH passes as CUDA kernels over the shared per-particle physics of physics/sph_particle.hpp
// (grid-stride loops, one thread per particle). The device solver around them, its neighbour sort
// (CUB) and its tests are issue 6; compiling them here keeps the shared physics nvcc-clean now.
#include "cuda_check.cuh"
#include "physics/sph_particle.hpp"

namespace rainflood::cuda {

__global__ void sph_density_kernel(physics::ParticleView v, physics::NeighbourGridView g, physics::BedView b,
                                   physics::SphParams p) {
  for (std::int64_t i = static_cast<std::int64_t>(blockIdx.x) * blockDim.x + threadIdx.x; i < v.n;
       i += static_cast<std::int64_t>(gridDim.x) * blockDim.x)
    physics::density_and_pressure(v, g, b, p, i);
}

__global__ void sph_acceleration_kernel(physics::ParticleView v, physics::NeighbourGridView g, physics::BedView b,
                                        physics::SphParams p) {
  for (std::int64_t i = static_cast<std::int64_t>(blockIdx.x) * blockDim.x + threadIdx.x; i < v.n;
       i += static_cast<std::int64_t>(gridDim.x) * blockDim.x)
    physics::acceleration(v, g, b, p, i);
}

__global__ void sph_integrate_kernel(physics::ParticleView v, physics::BedView b, physics::SphParams p, float dt,
                                     std::uint8_t* fate) {
  for (std::int64_t i = static_cast<std::int64_t>(blockIdx.x) * blockDim.x + threadIdx.x; i < v.n;
       i += static_cast<std::int64_t>(gridDim.x) * blockDim.x)
    fate[i] = static_cast<std::uint8_t>(physics::integrate_particle(v, b, p, i, dt));
}

}  // namespace rainflood::cuda
