#include "viewer/gl/camera_path.hpp"

#include <algorithm>
#include <sstream>

#include "core/csv.hpp"
#include "core/error.hpp"

namespace rainflood::viewer {

namespace {
constexpr const char* k_key = "--camera-path";

/// The words of a message, numbers in their shortest form.
template <class... T>
std::string text(const T&... parts) {
  std::ostringstream out;
  (out << ... << parts);
  return out.str();
}
constexpr const char* k_columns = "t_s,azimuth_deg,elevation_deg,distance_m[,target_east_m,target_north_m]";
}  // namespace

CameraPath CameraPath::read(const std::filesystem::path& file) {
  std::vector<CameraKey> keys;
  for (const auto& r : core::read_numeric_csv(file, k_key, k_columns, 4, 6, 1)) {
    CameraKey k{r[0], r[1], r[2], r[3], r.size() > 4 ? r[4] : 0.0, r.size() > 5 ? r[5] : 0.0};
    keys.push_back(k);
  }
  try {
    return CameraPath(std::move(keys));
  } catch (const ConfigError& e) {
    throw ConfigError(text(k_key, " '", file.string(), "': ", e.what()));
  }
}

CameraPath::CameraPath(std::vector<CameraKey> keys) : m_keys(std::move(keys)) {
  if (m_keys.empty()) throw ConfigError("no key frames; expected at least one row of " + std::string(k_columns));
  for (std::size_t i = 0; i < m_keys.size(); ++i) {
    const CameraKey& k = m_keys[i];
    if (i > 0 && !(k.t_s > m_keys[i - 1].t_s))
      throw ConfigError(text("key ", i + 1, " at t = ", k.t_s, " s does not come after the one before (t = ", m_keys[i - 1].t_s,
                             " s); expected increasing times"));
    if (!(k.elevation_deg >= 2 && k.elevation_deg <= 89))
      throw ConfigError(text("key ", i + 1, ": elevation ", k.elevation_deg, " degrees; expected 2 to 89"));
    if (!(k.distance_m >= 0)) throw ConfigError(text("key ", i + 1, ": distance ", k.distance_m, " m; expected >= 0 (0 = frame the DEM)"));
  }
}

OrbitCamera CameraPath::at(double t_s, const OrbitCamera& base, const std::function<double(const OrbitCamera&)>& framing) const {
  // The keys around t, and how far t lies between them (held at the ends).
  std::size_t hi = static_cast<std::size_t>(
      std::upper_bound(m_keys.begin(), m_keys.end(), t_s, [](double t, const CameraKey& k) { return t < k.t_s; }) - m_keys.begin());
  const std::size_t lo = hi == 0 ? 0 : hi - 1;
  hi = std::min(hi, m_keys.size() - 1);
  const CameraKey &a = m_keys[lo], &b = m_keys[hi];
  const double f = hi == lo ? 0.0 : std::clamp((t_s - a.t_s) / (b.t_s - a.t_s), 0.0, 1.0);
  auto mix = [f](double x, double y) { return x + f * (y - x); };
  auto posed = [&](const CameraKey& k) {  // the camera of key k alone
    OrbitCamera c = base;
    c.azimuth_deg = k.azimuth_deg;
    c.elevation_deg = k.elevation_deg;
    c.target = base.target + Eigen::Vector3d(k.east_m, k.north_m, 0.0);
    c.distance = k.distance_m > 0 ? k.distance_m : framing(c);
    return c;
  };
  const OrbitCamera ca = posed(a), cb = hi == lo ? ca : posed(b);
  OrbitCamera c = base;
  c.azimuth_deg = mix(ca.azimuth_deg, cb.azimuth_deg);
  c.elevation_deg = mix(ca.elevation_deg, cb.elevation_deg);
  c.distance = mix(ca.distance, cb.distance);
  c.target = ca.target + f * (cb.target - ca.target);
  return c;
}

}  // namespace rainflood::viewer
