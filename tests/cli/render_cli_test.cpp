// `rainflood render` end to end on the sample valley: headless PNG frames (Mesa's llvmpipe in CI),
// read back with GDAL; bad input gets one line and a non-zero exit.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <vector>

#include "gis/gis_test_util.hpp"

using namespace rainflood;
using test_support::TempDir;

namespace {
const std::string k_exe = RAINFLOOD_EXE;
const std::filesystem::path k_demo = std::filesystem::path(RAINFLOOD_SAMPLE_DEMS_DIR) / "demo.toml";
const std::filesystem::path k_sample = std::filesystem::path(RAINFLOOD_SAMPLE_DEMS_DIR) / "valley_utm33n_8m_small.tif";
// The demo's storm on the small valley: particles at the DEM cell, rain handed over every 0.1 s.
const std::string k_small_flow = " --set shallow.resolution_m=0 --set shallow.birth_depth_m=0.001 --set run.rain_dt_s=0.1";

std::string render_command(const TempDir& out, const std::string& extra) {
  return k_exe + " render " + test_support::quoted(k_demo) + " --set dem.path=" + test_support::quoted(k_sample) + k_small_flow +
         " --out " + test_support::quoted(out.path()) + " " + extra;
}

std::vector<std::uint8_t> read_rgb(const std::filesystem::path& png, int& w, int& h) {
  const auto ds = test_support::gdal_open(png);
  if (!ds) return {};
  w = ds->GetRasterXSize();
  h = ds->GetRasterYSize();
  std::vector<std::uint8_t> px(static_cast<std::size_t>(w) * h * 3);
  int bands[] = {1, 2, 3};
  if (ds->RasterIO(GF_Read, 0, 0, w, h, px.data(), w, h, GDT_Byte, 3, bands, 3, 3 * w, 1, nullptr) != CE_None) return {};
  return px;
}

/// Pixels of two RGB images of one size whose largest channel difference is more than `by` levels.
std::size_t pixels_differing(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b, int by) {
  std::size_t n = 0;
  for (std::size_t p = 0; p < std::min(a.size(), b.size()) / 3; ++p) {
    int d = 0;
    for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(static_cast<int>(a[3 * p + c]) - static_cast<int>(b[3 * p + c])));
    n += d > by;
  }
  return n;
}

}  // namespace

TEST(Render, WritesHeadlessFramesThatGdalReads) {
  TempDir out("render");
  const auto r = test_support::run_command(render_command(out, "--frames 3 --every 40 --width 320 --height 180"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("headless rendering on"), std::string::npos) << r.output;
  std::vector<std::vector<std::uint8_t>> frames;
  for (int f = 0; f < 3; ++f) {
    const auto png = out / ("frame_0000" + std::to_string(f) + ".png");
    int w = 0, h = 0;
    frames.push_back(read_rgb(png, w, h));
    ASSERT_FALSE(frames.back().empty()) << png;
    EXPECT_EQ(w, 320);
    EXPECT_EQ(h, 180);
    EXPECT_EQ(test_support::gdal_open(png)->GetRasterCount(), 4) << "RGBA";
  }
  for (const auto& e : std::filesystem::directory_iterator(out.path())) EXPECT_EQ(e.path().string().find(".part"), std::string::npos);
  // The terrain fills the middle of the picture, and the rain moves between frames.
  const auto& last = frames.back();
  const std::size_t centre = (90 * 320 + 160) * 3;
  EXPECT_NE(last[centre] + last[centre + 1] + last[centre + 2], 0);
  EXPECT_FALSE(std::equal(frames[1].begin(), frames[1].end(), frames[2].begin())) << "frames 1 and 2 are the same picture";
}

TEST(Render, AReplayOfFloodNcGivesTheLiveRunsImage) {
  // A short heavy storm on the small valley, run to a flood.nc (one slice at 180 s); the live render's
  // frame at 180 s and the replay of that slice, both without rain, splashes and overlay, read back
  // with GDAL: the same picture, pixel for pixel, with water in it.
  TempDir dir("replay");
  const std::string storm = " --set dem.path=" + test_support::quoted(k_sample) + k_small_flow +
                            " --set run.end_hours=0.05 --set run.output_every_s=180 --set rain.intensity_mm_h=500";
  const auto run = test_support::run_command(k_exe + " run " + test_support::quoted(k_demo) + storm + " --out " + test_support::quoted(dir / "run"));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const std::string view = " --no-rain --no-splashes --no-overlay --width 320 --height 180";
  const auto live = test_support::run_command(k_exe + " render " + test_support::quoted(k_demo) + storm + view +
                                              " --frames 2 --every 1800 --out " + test_support::quoted(dir / "live"));
  ASSERT_EQ(live.exit_code, 0) << live.output;
  const auto replay = test_support::run_command(k_exe + " render --replay " + test_support::quoted(dir / "run" / "flood.nc") + view +
                                                " --frames 1 --out " + test_support::quoted(dir / "replay"));
  ASSERT_EQ(replay.exit_code, 0) << replay.output;
  EXPECT_NE(replay.output.find("replaying"), std::string::npos) << replay.output;
  int w = 0, h = 0;
  const auto dry = read_rgb(dir / "live" / "frame_00000.png", w, h);
  const auto wet = read_rgb(dir / "live" / "frame_00001.png", w, h);
  const auto again = read_rgb(dir / "replay" / "frame_00000.png", w, h);
  ASSERT_FALSE(dry.empty());
  ASSERT_EQ(wet.size(), again.size());
  const std::size_t water = pixels_differing(wet, dry, 3), differ = pixels_differing(wet, again, 1);
  EXPECT_GT(water, 200u) << "the frame at 180 s shows water (0.67 m deep at most)";
  EXPECT_EQ(differ, 0u) << "the replay's picture is the live run's";
  // The speed colours too: the live run's speed map against flood.nc's speed slice.
  const std::string by_speed = view + " --water-colours speed --speed-top 1";
  const auto live_speed = test_support::run_command(k_exe + " render " + test_support::quoted(k_demo) + storm + by_speed +
                                                    " --frames 2 --every 1800 --out " + test_support::quoted(dir / "live_speed"));
  ASSERT_EQ(live_speed.exit_code, 0) << live_speed.output;
  const auto replay_speed = test_support::run_command(k_exe + " render --replay " + test_support::quoted(dir / "run" / "flood.nc") +
                                                      by_speed + " --frames 1 --out " + test_support::quoted(dir / "replay_speed"));
  ASSERT_EQ(replay_speed.exit_code, 0) << replay_speed.output;
  const auto wet_speed = read_rgb(dir / "live_speed" / "frame_00001.png", w, h);
  const auto again_speed = read_rgb(dir / "replay_speed" / "frame_00000.png", w, h);
  ASSERT_EQ(wet_speed.size(), again_speed.size());
  EXPECT_GT(pixels_differing(wet_speed, wet, 3), 200u) << "the speed colours are not the shaded water";
  EXPECT_EQ(pixels_differing(wet_speed, again_speed, 1), 0u) << "the replay's speed colours are the live run's";
  // A missing file and two sources get one line each.
  for (const std::string& bad : {std::string(" --replay /no/such/flood.nc"), " " + test_support::quoted(k_demo) + " --replay /no/such/flood.nc"}) {
    const auto r = test_support::run_command(k_exe + " render" + bad + " --out " + test_support::quoted(dir / "bad"));
    EXPECT_NE(r.exit_code, 0) << bad;
    EXPECT_NE(r.output.find("/no/such/flood.nc"), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line: " << r.output;
  }
}

TEST(Render, TheOrbitTurnsTheCameraAboutTheTerrain) {
  // Half a turn per frame: frame 1 looks from the other side, frame 2 from where frame 0 did (0.2 s
  // of flow later, so nearly the same picture).
  TempDir out("orbit");
  const auto r = test_support::run_command(render_command(out, "--frames 3 --every 1 --orbit 180 --no-rain --no-splashes --no-overlay --width 160 --height 90"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  int w = 0, h = 0;
  const auto f0 = read_rgb(out / "frame_00000.png", w, h), f1 = read_rgb(out / "frame_00001.png", w, h), f2 = read_rgb(out / "frame_00002.png", w, h);
  ASSERT_FALSE(f0.empty() || f1.empty() || f2.empty());
  auto changed = [&](const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
    return static_cast<double>(pixels_differing(a, b, 3)) / static_cast<double>(a.size() / 3);
  };
  EXPECT_GT(changed(f0, f1), 0.05) << "half a turn shows the terrain from the other side";
  EXPECT_LT(changed(f0, f2), 0.01) << "a whole turn comes back to the first view";
  std::printf("pixels changed: half a turn %.3f, a whole turn %.4f\n", changed(f0, f1), changed(f0, f2));
}

TEST(Render, ACameraPathPutsTheCameraWhereItsKeysSay) {
  // Keys at t = 0 (azimuth 0, elevation 30) and t = 1 ms (azimuth 90, elevation 50, 20 m east): frame 0
  // (t = 0) is the view of --azimuth 0 --elevation 30; frame 1 (t = 0.1 s, past the last key, which
  // holds) that of --azimuth 90 --elevation 50 with the target moved, which the flags cannot do, so it
  // differs from the view without the move.
  TempDir out("camera-path");
  const auto path = out / "path.csv";
  {
    std::ofstream f(path);
    f << "t_s,azimuth_deg,elevation_deg,distance_m,target_east_m,target_north_m\n0,0,30,0\n0.001,90,50,0,20,0\n";
  }
  const std::string common = " --frames 2 --every 1 --no-rain --no-splashes --no-overlay --width 160 --height 90";
  const auto along = test_support::run_command(render_command(out, common + " --camera-path " + test_support::quoted(path)));
  ASSERT_EQ(along.exit_code, 0) << along.output;
  TempDir first("camera-first"), last("camera-last");
  ASSERT_EQ(test_support::run_command(render_command(first, common + " --azimuth 0 --elevation 30")).exit_code, 0);
  ASSERT_EQ(test_support::run_command(render_command(last, common + " --azimuth 90 --elevation 50")).exit_code, 0);
  int w = 0, h = 0;
  const auto p0 = read_rgb(out / "frame_00000.png", w, h), p1 = read_rgb(out / "frame_00001.png", w, h);
  const auto a0 = read_rgb(first / "frame_00000.png", w, h), b1 = read_rgb(last / "frame_00001.png", w, h);
  ASSERT_FALSE(p0.empty() || p1.empty() || a0.empty() || b1.empty());
  EXPECT_EQ(pixels_differing(p0, a0, 1), 0u) << "the first key is the camera at t = 0";
  EXPECT_GT(pixels_differing(p1, b1, 3), 100u) << "the last key's target is 20 m east of the centre";
  EXPECT_GT(pixels_differing(p0, p1, 3), 1000u) << "the camera moved between the frames";
  // Bad paths: one line naming the option, the file and the line.
  {
    std::ofstream f(out / "back.csv");
    f << "0,0,30,0\n10,90,50,0\n5,90,50,0\n";
  }
  {
    std::ofstream f(out / "short.csv");
    f << "0,0,30\n";
  }
  for (const std::string name : {"back.csv", "short.csv", "none.csv"}) {
    const auto r = test_support::run_command(render_command(out, "--camera-path " + test_support::quoted(out / name)));
    EXPECT_NE(r.exit_code, 0) << name;
    EXPECT_NE(r.output.find("--camera-path"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(name), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line: " << r.output;
  }
}

TEST(Render, SaysWhenTheRainStepHidesTheDropsInFlight) {
  // A 10 s rain step against a fall of about 5 s (30 m at 6.5 m/s): every drop lands within a step.
  TempDir out("render-rain-step");
  const auto slow = test_support::run_command(render_command(out, "--frames 1 --set run.rain_dt_s=10 --width 64 --height 36"));
  ASSERT_EQ(slow.exit_code, 0) << slow.output;
  EXPECT_NE(slow.output.find("no drop is in flight"), std::string::npos) << slow.output;
  EXPECT_NE(slow.output.find("--set run.rain_dt_s="), std::string::npos) << "it says what draws the rain: " << slow.output;
  const auto fast = test_support::run_command(render_command(out, "--frames 1 --width 64 --height 36"));  // 0.1 s
  ASSERT_EQ(fast.exit_code, 0) << fast.output;
  EXPECT_EQ(fast.output.find("no drop is in flight"), std::string::npos) << fast.output;
}

TEST(Render, BadInputGetsOneLine) {
  TempDir out("render-bad");
  for (const std::string& bad : {std::string("--frames 0"), std::string("--width 4"), std::string("--environment /no/such/sky.png"),
                                 std::string("--elevation 95"), std::string("--drape /no/such/drape.tif")}) {
    SCOPED_TRACE(bad);
    const auto r = test_support::run_command(render_command(out, bad));
    EXPECT_NE(r.exit_code, 0);
    const std::string key = bad.substr(0, bad.find(' '));
    EXPECT_NE(r.output.find(key == "--environment" ? "/no/such/sky.png" : key), std::string::npos) << r.output;
    if (key == "--drape") {
      EXPECT_NE(r.output.find("/no/such/drape.tif"), std::string::npos) << r.output;
    }
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line: " << r.output;
  }
}

TEST(Preview, TheWindowDrawsTheRunUnderXvfb) {
  if (test_support::run_command("command -v xvfb-run").exit_code != 0) GTEST_SKIP() << "xvfb-run is not installed (package xvfb)";
  TempDir out("preview");
  const auto shot = out / "window.png";
  const auto r = test_support::run_command("xvfb-run -a -s '-screen 0 800x600x24' " + k_exe + " preview " + test_support::quoted(k_demo) +
                                           " --set dem.path=" + test_support::quoted(k_sample) + k_small_flow +
                                           " --frames 4 --every 5 --width 400 --height 300 --screenshot " + test_support::quoted(shot));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("preview: 4 frames"), std::string::npos) << r.output;
  int w = 0, h = 0;
  const auto px = read_rgb(shot, w, h);
  ASSERT_FALSE(px.empty());
  EXPECT_EQ(w, 400);
  EXPECT_EQ(h, 300);
  // The terrain in the middle is not the sky in the top-left corner.
  const std::size_t centre = (150 * 400 + 200) * 3, corner = (5 * 400 + 395) * 3;
  int diff = 0;
  for (int c = 0; c < 3; ++c) diff += std::abs(px[centre + c] - px[corner + c]);
  EXPECT_GT(diff, 20);
}

TEST(Render, VideoNeedsFfmpeg) {
  TempDir out("render-video");
  const bool have_ffmpeg = test_support::run_command("command -v ffmpeg").exit_code == 0;
  const auto r = test_support::run_command(render_command(out, "--frames 2 --every 10 --width 160 --height 90 --video"));
  if (have_ffmpeg) {
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_TRUE(std::filesystem::is_regular_file(out / "preview.mp4")) << r.output;
  } else {
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find("--video: ffmpeg is not on PATH"), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line: " << r.output;
    EXPECT_FALSE(std::filesystem::exists(out / "frame_00000.png")) << "it stops before rendering";
  }
}
