// The device-resident hand-off of a GPU run: the rain's births per cell, the births' placement, the
// carpet's binning and the surface given back to the rain all stay on the device; streams are ordered
// by events. Per coupled step one 4-byte read (how many particles were born, to grow the arrays) and one
// 8-byte read (the drained volume, for the exact balance on the host) cross to the host.
#include "cuda_backend.hpp"
#include "device_resident.cuh"

namespace rainflood::cuda {
namespace {

class DeviceHandOff final : public pipeline::HandOff {
public:
  DeviceHandOff(rain::RainModel* rain, DeviceRainAccess* device_rain, sph::Solver& sph, DeviceSphAccess& device_sph,
                carpet::Carpet& carpet, DeviceCarpetAccess& device_carpet)
      : m_rain(rain), m_device_rain(device_rain), m_sph(sph), m_device_sph(device_sph), m_carpet(carpet), m_device_carpet(device_carpet) {}

  [[nodiscard]] std::string where() const override { return "device (CUDA)"; }

  std::int64_t rain_births(std::uint64_t seed, std::uint32_t birth_step) override {
    if (!m_device_rain) return 0;
    const std::uint32_t* births = m_device_rain->drain_particles_on_device(m_sph.run().particle_volume);
    order_streams(m_device_rain->device_stream(), m_device_sph.device_stream());
    const std::int64_t born = m_device_sph.add_births_on_device(births, seed, birth_step);
    order_streams(m_device_sph.device_stream(), m_device_rain->device_stream());  // the next drain waits for the placement
    return born;
  }

  void surface_to_rain(double dt, pipeline::ParticleCache&) override {
    m_device_carpet.update_on_device(m_device_sph.device_particles(), m_sph.datum(), dt, m_device_sph.device_stream());
    order_streams(m_device_carpet.device_stream(), m_device_sph.device_stream());  // the solver may move them again
    if (!m_device_rain) return;
    m_device_rain->set_height_field_on_device(m_device_carpet.surface_on_device(), m_device_carpet.device_stream());
    order_streams(m_device_rain->device_stream(), m_device_carpet.device_stream());  // the next surface waits for the copy
  }

  [[nodiscard]] core::Grid<float> surface() override { return m_carpet.surface_on_dem(); }

  void restore_surface(const core::Grid<float>& surface) override {
    if (m_rain) m_rain->set_height_field(surface);
  }

private:
  rain::RainModel* m_rain;
  DeviceRainAccess* m_device_rain;
  sph::Solver& m_sph;
  DeviceSphAccess& m_device_sph;
  carpet::Carpet& m_carpet;
  DeviceCarpetAccess& m_device_carpet;
};

}  // namespace

std::unique_ptr<pipeline::HandOff> make_device_hand_off(const terrain::Terrain&, rain::RainModel* rain, sph::Solver& sph,
                                                        carpet::Carpet* carpet) {
  auto* device_sph = dynamic_cast<DeviceSphAccess*>(&sph);
  auto* device_carpet = dynamic_cast<DeviceCarpetAccess*>(carpet);
  auto* device_rain = dynamic_cast<DeviceRainAccess*>(rain);
  if (!device_sph || !device_carpet || (rain && !device_rain)) return nullptr;
  return std::make_unique<DeviceHandOff>(rain, device_rain, sph, *device_sph, *carpet, *device_carpet);
}

}  // namespace rainflood::cuda
