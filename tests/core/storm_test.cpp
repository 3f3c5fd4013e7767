// The storm's time integral is exact, and bad hyetographs are refused with their value named.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "rain/storm.hpp"

using namespace rainflood;
using rain::Hyetograph;
using rain::Interpolation;

namespace {
std::filesystem::path write_temp(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::temp_directory_path() / ("rainflood_storm_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto p = dir / name;
  std::ofstream(p) << text;
  return p;
}
std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Hyetograph, ConstantIntegral) {
  const Hyetograph h = Hyetograph::constant(36.0, 100.0, 3700.0);  // 36 mm/h = 1e-5 m/s
  EXPECT_DOUBLE_EQ(h.cumulative_depth_m(50.0), 0.0);
  EXPECT_NEAR(h.cumulative_depth_m(1100.0), 1e-5 * 1000.0, 1e-15);
  EXPECT_NEAR(h.cumulative_depth_m(1e6), 0.036, 1e-15);
  EXPECT_DOUBLE_EQ(h.next_breakpoint(0.0), 100.0);
  EXPECT_DOUBLE_EQ(h.next_breakpoint(100.0), 3700.0);
}

TEST(Hyetograph, LinearIntegralIsTrapezoidal) {
  const Hyetograph h({{0, 0}, {3600, 72}, {7200, 0}}, Interpolation::Linear, "test");
  // Triangle: peak 72 mm/h = 2e-5 m/s, base 7200 s -> 0.072 m in total; half by the peak.
  EXPECT_NEAR(h.cumulative_depth_m(3600), 0.036, 1e-15);
  EXPECT_NEAR(h.cumulative_depth_m(7200), 0.072, 1e-15);
  // At 1800 s the intensity is 1e-5 m/s: area of the small triangle = 0.5 * 1800 * 1e-5.
  EXPECT_NEAR(h.cumulative_depth_m(1800), 0.009, 1e-15);
  EXPECT_NEAR(h.intensity_m_s(1800), 1e-5, 1e-18);
}

TEST(Hyetograph, CsvReadsAndRejectsBadRows) {
  const auto ok = write_temp("ok.csv", "time_s,intensity_mm_h\n0,10\n600,30\n1200,0\n");
  const Hyetograph h = rain::read_hyetograph_csv(ok, Interpolation::Step);
  ASSERT_EQ(h.points().size(), 3u);
  EXPECT_NEAR(h.cumulative_depth_m(1200), (10 + 30) / 3.6e6 * 600, 1e-15);

  const auto negative = write_temp("neg.csv", "time_s,intensity_mm_h\n0,10\n600,-5\n1200,0\n");
  EXPECT_NE(message_of([&] { rain::read_hyetograph_csv(negative, Interpolation::Step); }).find("-5 mm/h"),
            std::string::npos);
  const auto order = write_temp("order.csv", "time_s,intensity_mm_h\n0,10\n600,5\n300,0\n");
  const std::string m = message_of([&] { rain::read_hyetograph_csv(order, Interpolation::Step); });
  EXPECT_NE(m.find("order.csv"), std::string::npos) << m;
  EXPECT_NE(m.find("300"), std::string::npos) << m;
  const auto junk = write_temp("junk.csv", "time_s,intensity_mm_h\n0,10\nabc,5\n");
  EXPECT_NE(message_of([&] { rain::read_hyetograph_csv(junk, Interpolation::Step); }).find("line 3"),
            std::string::npos);
  EXPECT_NE(message_of([&] { rain::read_hyetograph_csv("/nonexistent/x.csv", Interpolation::Step); }).find("cannot open"),
            std::string::npos);
}

TEST(Storm, FramesMustBeOrdered) {
  rain::Storm s;
  s.frames.push_back({0, 600, core::Grid<float>(2, 2, 1e-5f)});
  s.frames.push_back({300, 900, core::Grid<float>(2, 2, 1e-5f)});
  EXPECT_NE(message_of([&] { s.validate("grid"); }).find("before the previous frame ends"), std::string::npos);
}
