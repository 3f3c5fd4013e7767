#pragma once
// A camera path for `rainflood render --camera-path FILE.csv`: key frames at simulated times, the
// orbit camera's azimuth, elevation and distance and its target's offset from the DEM's centre,
// interpolated linearly in between (an azimuth from 0 to 360 is a whole turn); before the first key
// and after the last the camera holds that key.
#include <filesystem>
#include <functional>
#include <vector>

#include "viewer/gl/camera.hpp"

namespace rainflood::viewer {

struct CameraKey {
  double t_s = 0;            ///< simulated time [s]
  double azimuth_deg = 0;    ///< from east, counter-clockwise
  double elevation_deg = 0;  ///< above the horizon, 2 to 89
  double distance_m = 0;     ///< from the target; 0 = the distance that frames the whole DEM
  double east_m = 0;         ///< the target east of the DEM's centre [m]
  double north_m = 0;        ///< the target north of the DEM's centre [m]
};

class CameraPath {
public:
  /// Reads "t_s,azimuth_deg,elevation_deg,distance_m[,target_east_m,target_north_m]" rows, at least
  /// one, with times increasing. Throws ConfigError naming --camera-path, the file, the line and the
  /// value.
  static CameraPath read(const std::filesystem::path& file);
  explicit CameraPath(std::vector<CameraKey> keys);

  /// The camera at simulated time t_s [s]: `base` (the DEM's centre as target, the lens) moved to the
  /// path's interpolated key; a key's distance 0 is `framing(camera at that key)`, the distance that
  /// frames the DEM as that key looks.
  [[nodiscard]] OrbitCamera at(double t_s, const OrbitCamera& base, const std::function<double(const OrbitCamera&)>& framing) const;
  [[nodiscard]] const std::vector<CameraKey>& keys() const { return m_keys; }

private:
  std::vector<CameraKey> m_keys;
};

}  // namespace rainflood::viewer
