#pragma once
// Water volume is counted in integers of k_volume_unit_m3, so that sums do not depend on the
// order of additions (OpenMP threads, GPU atomics): the mass balance closes exactly, on any backend.
#include <cstdint>

namespace rainflood::physics {

inline constexpr double k_volume_unit_m3 = 1e-12;  ///< one count = 1e-12 m^3 (a cubic 0.1 mm)
using VolumeCount = std::uint64_t;                 ///< per cell or per drop; up to 1.8e7 m^3
__extension__ typedef unsigned __int128 VolumeTotal;  ///< sums over a domain, never overflow

inline double to_m3(VolumeCount count) { return static_cast<double>(count) * k_volume_unit_m3; }
inline double to_m3(VolumeTotal count) { return static_cast<double>(count) * k_volume_unit_m3; }

}  // namespace rainflood::physics
