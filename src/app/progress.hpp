#pragma once
// One progress line, rewritten in place on a terminal and printed every few seconds otherwise.
#include <chrono>
#include <deque>
#include <functional>
#include <string>
#include <utility>

namespace rainflood::app {

/// The simulation's recent speed (simulated seconds per wall second) over the last `window_s` of wall
/// time: the ETA must follow a run that slows as its particles multiply, which the average since the
/// start does not (a storm's first minutes are cheap).
class RecentRate {
public:
  explicit RecentRate(double window_s = 60.0) : m_window(window_s) {}
  /// A sample at wall time `wall_s` [s since the start] and simulated time `sim_s` [s]; both grow.
  void add(double wall_s, double sim_s);
  /// Simulated seconds per wall second between the oldest sample inside the window (or the last one
  /// before it) and the newest; 0 before two samples.
  [[nodiscard]] double speed() const;

private:
  double m_window;
  std::deque<std::pair<double, double>> m_samples;  ///< (wall, sim)
};

class Progress {
public:
  explicit Progress(double end_time_s);
  /// Prints when at least 0.5 s (terminal) or 5 s of wall time has passed since the last line, or on
  /// `force`. `counts` is only called when a line is printed (it may sum device buffers).
  void update(double sim_time_s, const std::function<std::string()>& counts, bool force = false);
  void finish();
  [[nodiscard]] double wall_seconds() const;

private:
  double m_end;
  std::chrono::steady_clock::time_point m_start;
  std::chrono::steady_clock::time_point m_last;
  bool m_tty;
  bool m_printed = false;
  RecentRate m_rate;
};

/// "01:02:03"
std::string clock_time(double seconds);

}  // namespace rainflood::app
