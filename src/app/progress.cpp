#include "app/progress.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>

namespace rainflood::app {

std::string clock_time(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--:--";
  const auto s = static_cast<long long>(seconds + 0.5);
  return fmt::format("{:02d}:{:02d}:{:02d}", s / 3600, (s / 60) % 60, s % 60);
}

void RecentRate::add(double wall_s, double sim_s) {
  m_samples.emplace_back(wall_s, sim_s);
  // Keep one sample at or before the window's start, so the span always covers the window.
  while (m_samples.size() > 2 && m_samples[1].first <= wall_s - m_window) m_samples.pop_front();
}

double RecentRate::speed() const {
  if (m_samples.size() < 2) return 0.0;
  const auto& [w0, s0] = m_samples.front();
  const auto& [w1, s1] = m_samples.back();
  return w1 > w0 ? (s1 - s0) / (w1 - w0) : 0.0;
}

Progress::Progress(double end_time_s)
    : m_end(end_time_s), m_start(std::chrono::steady_clock::now()), m_last(m_start), m_tty(isatty(fileno(stderr)) != 0) {}

double Progress::wall_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
}

void Progress::update(double t, const std::function<std::string()>& counts, bool force) {
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - m_last).count();
  if (!force && since < (m_tty ? 0.5 : 5.0)) return;
  m_last = now;
  const double wall = wall_seconds();
  const double speed = wall > 0 ? t / wall : 0.0;
  m_rate.add(wall, t);
  const double recent = m_rate.speed();
  const double eta = recent > 0 ? (m_end - t) / recent : NAN;
  const std::string line = fmt::format("sim {} / {} | wall {} | x{:.1f} real time | ETA {} | {}", clock_time(t),
                                       clock_time(m_end), clock_time(wall), speed, clock_time(eta), counts());
  std::fprintf(stderr, m_tty ? "\r%s\033[K" : "%s\n", line.c_str());
  m_printed = true;
}

void Progress::finish() {
  if (m_tty && m_printed) std::fprintf(stderr, "\n");
}

}  // namespace rainflood::app
