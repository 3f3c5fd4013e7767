#pragma once
// Point and line inflow sources with a hydrograph (time, m^3/s): a river or a culvert entering the
// domain. Volume is counted exactly, in the same units as the rain (physics/volume_units.hpp).
#include <filesystem>
#include <string>
#include <vector>

#include "physics/volume_units.hpp"
#include "rain/storm.hpp"
#include "sph/solver.hpp"

namespace rainflood::sph {

struct HydrographPoint {
  double time_s;
  double discharge_m3_s;
};

/// Discharge over time, step or linear between points, zero outside them.
class Hydrograph {
public:
  Hydrograph() = default;
  /// @pre strictly increasing times, discharges >= 0 (checked: ConfigError naming `source`)
  Hydrograph(std::vector<HydrographPoint> points, rain::Interpolation interpolation, const std::string& source);
  /// Volume [m^3] delivered from time 0 to t: the exact integral.
  [[nodiscard]] double cumulative_volume_m3(double t) const;
  [[nodiscard]] double discharge_m3_s(double t) const;

private:
  // The same piecewise integral as a hyetograph's, with m^3/s in the place of m/s.
  rain::Hyetograph m_series;
};

/// Reads "time_s,discharge_m3_s" rows; errors name `key` and the file.
Hydrograph read_hydrograph_csv(const std::filesystem::path& path, rain::Interpolation interpolation,
                               const std::string& key);

/// A source at a point (x0, y0) or along the segment to (x1, y1), local metres.
struct InflowSource {
  std::string name;
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  Hydrograph hydrograph;
};

/// Everything needed to place new particles.
struct BirthContext {
  const core::Grid<float>* bed;  ///< above datum [m]
  const ParticleBatch* water;    ///< the particles now (solver frame): the local water top at each slot
  double dx, dy, spacing;
  std::uint64_t seed;
};

class InflowSet {
public:
  InflowSet() = default;
  /// @param particle_volume counts per particle (SphRun::particle_volume)
  InflowSet(std::vector<InflowSource> sources, physics::VolumeCount particle_volume);

  /// Books the volume of [time(), t_end] and appends the whole particles it makes to `out`;
  /// the rest stays in each source's remainder.
  ///
  /// Where: each source owns a lattice of slots of spacing s, a strip one DEM cell wide along a line
  /// source, a square one cell wide around a point source. Births take the slots in a fixed scrambled
  /// order that goes on from one call to the next, so that a slot is used again only after the whole
  /// lattice has been: a birth starts s above the highest particle within one slot of it (or on the
  /// bed), and the particle born there last has had time to fall into the water. Taking the highest
  /// particle of a whole DEM cell instead let births stack on the ones still falling, higher with every
  /// step, once a source gave a cell a particle per step.
  void advance(double t_end, const BirthContext& where, ParticleBatch& out);
  [[nodiscard]] physics::VolumeTotal delivered() const { return m_delivered; }
  [[nodiscard]] physics::VolumeTotal remainder() const;
  [[nodiscard]] const std::vector<InflowSource>& sources() const { return m_sources; }
  [[nodiscard]] double time() const { return m_time; }

  /// Checkpoint state: remainders, booked counts, delivered total, time.
  struct State {
    std::vector<physics::VolumeCount> remainder;
    std::vector<physics::VolumeTotal> booked;
    std::vector<std::uint64_t> births;  ///< per source, since the start: the next slot in its order
    physics::VolumeTotal delivered = 0;
    double time = 0;
  };
  [[nodiscard]] State save_state() const { return {m_remainder, m_booked, m_births, m_delivered, m_time}; }
  void restore_state(const State& s) {
    m_remainder = s.remainder;
    m_booked = s.booked;
    m_births = s.births;
    m_delivered = s.delivered;
    m_time = s.time;
  }

private:
  std::vector<InflowSource> m_sources;
  std::vector<physics::VolumeCount> m_remainder;
  std::vector<physics::VolumeTotal> m_booked;  ///< counts booked per source, llround of the integral
  std::vector<std::uint64_t> m_births;         ///< particles born per source
  physics::VolumeCount m_particle_volume = 1;
  physics::VolumeTotal m_delivered = 0;
  double m_time = 0;
};

}  // namespace rainflood::sph
