#pragma once
// One progress line, rewritten in place on a terminal and printed every few seconds otherwise.
#include <chrono>
#include <functional>
#include <string>

namespace rainflood::app {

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
};

/// "01:02:03"
std::string clock_time(double seconds);

}  // namespace rainflood::app
