#pragma once
// What the CUDA backends offer one another so that a GPU run keeps its state on the device: the
// solver's particle arrays, the rain's matrix and height field, the carpet's surface. The device
// hand-off (device_hand_off.cu) finds these by dynamic_cast on the backends it is given.
#include <cuda_runtime.h>

#include <cstdint>

#include "physics/volume_units.hpp"

namespace rainflood::cuda {

/// Device pointers to the particle positions (solver frame), valid until the solver next changes.
struct DeviceParticles {
  const float* x;
  const float* y;
  const float* z;
  std::int64_t n;
};

/// Makes `consumer` wait for the work issued so far on `producer`, without a host synchronisation.
void order_streams(cudaStream_t producer, cudaStream_t consumer);

class DeviceSphAccess {
public:
  virtual ~DeviceSphAccess() = default;
  [[nodiscard]] virtual cudaStream_t device_stream() const = 0;
  [[nodiscard]] virtual DeviceParticles device_particles() = 0;
  /// Appends births[c] particles to each terrain cell c (device array, row-major), placed by
  /// physics::birth_position on the current column tops; at rest. One host read: the total.
  /// @return particles added
  virtual std::int64_t add_births_on_device(const std::uint32_t* births, std::uint64_t seed, std::uint32_t step) = 0;
};

class DeviceRainAccess {
public:
  virtual ~DeviceRainAccess() = default;
  [[nodiscard]] virtual cudaStream_t device_stream() const = 0;
  /// drain_particles without the host copy: the births per cell stay on the device (valid until the
  /// next drain). The drained volume is read back (8 bytes) for the host's balance.
  [[nodiscard]] virtual const std::uint32_t* drain_particles_on_device(physics::VolumeCount particle_volume) = 0;
  /// set_height_field from a device array of the terrain grid's size [m, absolute], NaN = nodata.
  virtual void set_height_field_on_device(const float* heights, cudaStream_t producer) = 0;
};

class DeviceCarpetAccess {
public:
  virtual ~DeviceCarpetAccess() = default;
  /// update() from device particles, ordered after `producer`.
  virtual void update_on_device(const DeviceParticles& particles, double datum, double dt, cudaStream_t producer) = 0;
  /// surface_on_dem() on the device: valid until the next update; ready on `device_stream()`.
  [[nodiscard]] virtual const float* surface_on_device() = 0;
  [[nodiscard]] virtual cudaStream_t device_stream() const = 0;
};

}  // namespace rainflood::cuda
