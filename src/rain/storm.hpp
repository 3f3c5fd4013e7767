#pragma once
// The storm: how much rain falls where and when. Intensities are in mm/h at the user's edge and
// in m/s inside. A storm is separable within each of its segments: I(x, t) = S_k(x) * T(t).
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/grid.hpp"

namespace rainflood::rain {

/// Converts mm/h to m/s.
inline constexpr double mm_per_h_to_m_per_s(double mm_h) { return mm_h / 1000.0 / 3600.0; }

/// One point of a hyetograph: from time_s on (step) or at time_s (linear), intensity mm/h.
struct HyetographPoint {
  double time_s;
  double intensity_mm_h;
};

enum class Interpolation { Step, Linear };

/// A spatially uniform intensity over time, as a piecewise-constant or piecewise-linear function.
/// Zero before the first point and after the last one.
class Hyetograph {
public:
  Hyetograph() = default;
  /// @pre points sorted by strictly increasing time, intensities >= 0 (checked: ConfigError naming `source`)
  Hyetograph(std::vector<HyetographPoint> points, Interpolation interpolation, const std::string& source);

  /// A constant intensity [mm/h] from start_s to end_s.
  static Hyetograph constant(double intensity_mm_h, double start_s, double end_s);

  /// Rain depth [m] fallen from time 0 to t: the exact integral of the intensity.
  [[nodiscard]] double cumulative_depth_m(double t) const;
  /// Intensity [m/s] at t.
  [[nodiscard]] double intensity_m_s(double t) const;
  /// The first time > t where the intensity's formula changes (a step must not straddle it), or +inf.
  [[nodiscard]] double next_breakpoint(double t) const;
  [[nodiscard]] const std::vector<HyetographPoint>& points() const { return m_points; }
  [[nodiscard]] Interpolation interpolation() const { return m_interp; }

private:
  std::vector<HyetographPoint> m_points;
  Interpolation m_interp = Interpolation::Step;
  std::vector<double> m_cumulative;  ///< depth [m] at each point
};

/// Reads a hyetograph CSV: a header line, then "time_s,intensity_mm_h" rows.
/// Every problem (missing file, bad number, negative intensity, times out of order) is a
/// ConfigError that names the file, the line and the value.
Hyetograph read_hyetograph_csv(const std::filesystem::path& path, Interpolation interpolation);

/// One frame of a gridded storm, already resampled onto the simulation grid: intensity [m/s] per cell
/// over [start_s, end_s). NaN cells carry no rain.
struct StormFrame {
  double start_s;
  double end_s;
  core::Grid<float> intensity_m_s;
};

/// The storm a rain model is driven by: uniform (a hyetograph) or gridded (frames).
struct Storm {
  Hyetograph uniform;               ///< used when frames is empty
  std::vector<StormFrame> frames;   ///< gridded series, sorted, non-overlapping

  [[nodiscard]] bool gridded() const { return !frames.empty(); }
  /// The first breakpoint after t of either form.
  [[nodiscard]] double next_breakpoint(double t) const;
  /// Index of the frame active at t, or -1.
  [[nodiscard]] int frame_at(double t) const;
  /// Checks order and values; throws ConfigError naming `source`.
  void validate(const std::string& source) const;
};

}  // namespace rainflood::rain
