// Headless frames through EGL (Mesa's llvmpipe on a machine without a GPU): the water is drawn where
// the carpet is wet and nowhere else, and the rain's colour follows the environment map as the PRT
// predicts.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "viewer/gl/gl_context.hpp"
#include "core/error.hpp"
#include "report/palettes.hpp"
#include "report/colour_ramp.hpp"
#include "viewer/gl/camera_path.hpp"
#include "viewer/gl/scene_renderer.hpp"

using namespace rainflood;
using namespace rainflood::viewer;

namespace {

terrain::Terrain plane(int n, double cell) {
  terrain::Terrain t;
  t.elevation = core::Grid<float>(n, n, 0.0f);
  t.valid = core::Grid<std::uint8_t>(n, n, 1);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) t.elevation.at(i, j) = 100.0f + 0.02f * static_cast<float>(i + j);  // a gentle slope
  t.dx = t.dy = cell;
  t.grid.nx = n;
  t.grid.ny = n;
  return t;
}

std::vector<std::uint8_t> render(SceneRenderer& r, const FrameData& f, const OrbitCamera& cam, int w, int h) {
  OffscreenTarget target(w, h);
  target.bind();
  r.draw(f, cam, w, h);
  return target.read_rgba();
}

/// An orthographic camera straight down on (x, y), half_m metres from the centre to the top edge.
OrbitCamera top_down(double x, double y, double half_m) {
  OrbitCamera c;
  c.target = Eigen::Vector3d(x, y, 0);
  c.fov_deg = 0;
  c.distance = half_m;
  return c;
}

bool differs(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b, std::size_t px) {
  int d = 0;
  for (int c = 0; c < 3; ++c) d += std::abs(static_cast<int>(a[4 * px + c]) - static_cast<int>(b[4 * px + c]));
  return d > 6;
}

class Headless : public ::testing::Test {
protected:
  void SetUp() override {
    try {
      context = make_headless_context();
    } catch (const std::exception& e) {
      GTEST_SKIP() << "no headless OpenGL here: " << e.what();
    }
  }
  std::unique_ptr<GlContext> context;
};

}  // namespace

TEST_F(Headless, WaterIsDrawnWhereTheCarpetIsWetAndNowhereElse) {
  const int n = 40;
  const terrain::Terrain t = plane(n, 1.0);
  SceneRenderer r(t, default_environment(), {});
  const OrbitCamera top = top_down(20, 20, 20);  // the whole 40 m domain
  // Wet in the west half (columns < 20), dry in the east half.
  core::Grid<float> depth(n, n, 0.0f);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < 20; ++i) depth.at(i, j) = 0.3f;
  const int w = 200, h = 200;
  FrameData dry;
  FrameData wet;
  wet.depth = &depth;
  const auto a = render(r, dry, top, w, h);
  const auto b = render(r, wet, top, w, h);
  std::size_t wet_px = 0, wet_changed = 0, dry_px = 0, dry_changed = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double east = (x + 0.5) / w * 40.0;  // [m]
      const double south = (y + 0.5) / h * 40.0;
      const std::size_t p = static_cast<std::size_t>(y) * w + x;
      if (south < 0.5 || south > 39.5) continue;  // the mesh spans the cell centres only
      if (east > 0.5 && east < 18.5) {
        ++wet_px;
        wet_changed += differs(a, b, p);
      } else if (east > 21.5) {  // beyond the shore's one-cell blend
        ++dry_px;
        dry_changed += differs(a, b, p);
      }
    }
  EXPECT_GT(static_cast<double>(wet_changed) / static_cast<double>(wet_px), 0.99) << "water pixels where the carpet is wet";
  EXPECT_EQ(dry_changed, 0u) << "no water pixels where it is dry";
  // Deeper water is darker (the depth tint) under a bright sky.
  for (auto& d : depth.data) d = d > 0 ? 2.0f : 0.0f;
  const auto deep = render(r, wet, top, w, h);
  double shallow_sum = 0, deep_sum = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w / 4; ++x) {
      const std::size_t p = static_cast<std::size_t>(y) * w + x;
      shallow_sum += b[4 * p] + b[4 * p + 1] + b[4 * p + 2];
      deep_sum += deep[4 * p] + deep[4 * p + 1] + deep[4 * p + 2];
    }
  EXPECT_LT(deep_sum, 0.9 * shallow_sum);
}

TEST_F(Headless, RainColourFollowsTheEnvironmentAsThePrtPredicts) {
  const terrain::Terrain t = plane(8, 1.0);
  RenderOptions opt;
  opt.sky = false;  // black behind the drops: a pixel is alpha x the drop's radiance
  opt.drop_scale = 100;
  SceneRenderer r(t, default_environment(), opt);
  // Looking north, away from the terrain, at a sheet of falling drops.
  OrbitCamera cam;
  cam.target = Eigen::Vector3d(4, -200, 5);
  cam.distance = 30;
  cam.azimuth_deg = -90;  // the camera south of the target
  cam.elevation_deg = 2;
  cam.fov_deg = 10;
  std::vector<float> xyz, vel;
  for (int k = 0; k < 400; ++k) {
    xyz.insert(xyz.end(), {4.0f - 2.0f + 0.2f * static_cast<float>(k % 20), -200.0f, 5.0f - 2.0f + 0.2f * static_cast<float>(k / 20)});
    vel.insert(vel.end(), {0.0f, 0.0f, -7.0f});
  }
  FrameData f;
  f.drop_xyz = &xyz;
  f.drop_velocity = &vel;
  const Eigen::Vector3d view = (cam.target - cam.eye()).normalized();
  auto upper_lower = [](Eigen::Vector3d up, Eigen::Vector3d low) {
    EnvironmentMap m = uniform_environment(up, 64, 32);
    for (int v = 16; v < 32; ++v)
      for (int u = 0; u < 64; ++u)
        for (int c = 0; c < 3; ++c) m.rgb[3 * (static_cast<std::size_t>(v) * 64 + u) + c] = static_cast<float>(low(c));
    return m;
  };
  const EnvironmentMap blue = upper_lower({0.15, 0.35, 1.0}, {0.3, 0.3, 0.3});
  const EnvironmentMap red = upper_lower({1.0, 0.35, 0.15}, {0.3, 0.3, 0.3});
  double measured_ratio[2], predicted_ratio[2];
  int k = 0;
  for (const EnvironmentMap* env : {&blue, &red}) {
    r.set_environment(*env);
    const auto px = render(r, f, cam, 160, 120);
    double sum[3] = {0, 0, 0};
    std::size_t lit = 0;
    for (std::size_t p = 0; p < px.size() / 4; ++p) {
      if (px[4 * p] + px[4 * p + 1] + px[4 * p + 2] == 0) continue;
      ++lit;
      for (int c = 0; c < 3; ++c) sum[c] += px[4 * p + c];
    }
    ASSERT_GT(lit, 500u) << "the rain must cover pixels";
    // The PRT: the RTF turned to the view direction, dotted with the map's coefficients.
    const ShVector transfer = sh_rotate_zonal(r.drop_transfer().zonal(), view);
    const Eigen::Vector3d radiance = r.environment_sh().transpose() * transfer;
    measured_ratio[k] = sum[0] / sum[2];
    predicted_ratio[k] = std::pow(radiance(0) / radiance(2), 1 / 2.2);  // written with gamma 2.2
    EXPECT_NEAR(measured_ratio[k], predicted_ratio[k], 0.05 * predicted_ratio[k]) << (k ? "red" : "blue") << " sky";
    ++k;
  }
  EXPECT_GT(measured_ratio[1], 1.5 * measured_ratio[0]) << "a red sky makes redder rain";
}

TEST_F(Headless, TheSkyIsInTheDefaultFrame) {
  // The default camera (elevation 20 degrees, the view tilted up so the horizon shows): the top row's
  // centre pixel is the environment's sky in that ray's direction, and that ray points above the horizon.
  const int n = 40;
  const terrain::Terrain t = plane(n, 10.0);
  const EnvironmentMap env = default_environment();
  SceneRenderer r(t, env, {});
  OrbitCamera cam;
  cam.target = r.centre();
  cam.distance = 1.9 * r.radius();
  const int w = 320, h = 180;
  const auto px = render(r, FrameData{}, cam, w, h);
  constexpr double deg = 3.14159265358979 / 180;
  const double a = (cam.azimuth_deg + 180) * deg;  // the camera looks away from its azimuth
  const double tan_half = std::tan(0.5 * cam.fov_deg * deg);
  // The direction through the top row's centre pixel: the view's forward vector turned up by the
  // pixel's angle in the image plane.
  const double p = cam.view_pitch_deg() * deg;
  const Eigen::Vector3d forward(std::cos(-p) * std::cos(a), std::cos(-p) * std::sin(a), std::sin(-p));
  const Eigen::Vector3d up(-std::sin(-p) * std::cos(a), -std::sin(-p) * std::sin(a), std::cos(-p));
  const Eigen::Vector3d ray = (forward + tan_half * (1.0 - 1.0 / h) * up).normalized();
  ASSERT_GT(ray.z(), 0.0);
  const Eigen::Vector3d sky = env.sample(ray);
  const std::size_t centre = static_cast<std::size_t>(w / 2);  // row 0 is the top (read_rgba flips)
  for (int c = 0; c < 3; ++c) {
    const double expected = 255.0 * std::pow(sky(c), 1.0 / 2.2);
    EXPECT_NEAR(px[4 * centre + c], expected, 6.0) << "channel " << c;
  }
  // And the sky is bluer than it is red, and brighter than the land below the horizon (bottom row).
  EXPECT_GT(px[4 * centre + 2], px[4 * centre]);
  const std::size_t bottom = static_cast<std::size_t>(h - 1) * w + 5;
  EXPECT_GT(px[4 * centre] + px[4 * centre + 1] + px[4 * centre + 2], px[4 * bottom] + px[4 * bottom + 1] + px[4 * bottom + 2] + 60);
}

TEST_F(Headless, DepthColoursFollowTheReportsLegendAndTheShoreFadesIn) {
  const int n = 40;
  const terrain::Terrain t = plane(n, 1.0);
  RenderOptions opt;
  opt.water_colours = WaterColours::Depth;
  opt.depth_top_m = 1.0;
  SceneRenderer r(t, default_environment(), opt);
  const OrbitCamera top = top_down(20, 20, 20);
  // Columns 0-9: 0.75 m; 10-19: 0.25 m; 20-29: a shore film of 1.5 x the wet threshold; 30-39: dry.
  core::Grid<float> depth(n, n, 0.0f);
  const float film = static_cast<float>(1.5 * opt.wet_threshold_m);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < 30; ++i) depth.at(i, j) = i < 10 ? 0.75f : (i < 20 ? 0.25f : film);
  const int w = 200, h = 200;
  FrameData dry, wet;
  wet.depth = &depth;
  const auto a = render(r, dry, top, w, h);
  const auto b = render(r, wet, top, w, h);
  EXPECT_DOUBLE_EQ(r.depth_top(), 1.0);
  auto pixel = [&](const std::vector<std::uint8_t>& img, double east_m, double south_m, int c) {
    const int x = static_cast<int>(east_m / 40.0 * w), y = static_cast<int>(south_m / 40.0 * h);
    return static_cast<double>(img[4 * (static_cast<std::size_t>(y) * w + x) + c]);
  };
  const std::vector<report::RampStop> ramp = report::scaled(report::depth_ramp(), 0.0, 1.0);
  for (double d : {0.75, 0.25}) {
    const double east = d > 0.5 ? 5.0 : 15.0;
    const report::Rgb expected = report::ramp_colour(ramp, d);
    // Seen straight down: the legend's colour, plus the sky's 2 % reflection at normal incidence (x 0.3).
    EXPECT_NEAR(pixel(b, east, 20, 0), 255 * expected.r, 8) << "red at " << d << " m";
    EXPECT_NEAR(pixel(b, east, 20, 1), 255 * expected.g, 8) << "green at " << d << " m";
    EXPECT_NEAR(pixel(b, east, 20, 2), 255 * expected.b, 8) << "blue at " << d << " m";
  }
  // The shore film: partly there (smoothstep over 1 to 2.5 thresholds: 26 % at 1.5), between the dry
  // bed and the full colour of the same depth.
  const report::Rgb film_colour = report::ramp_colour(ramp, film);
  const double bed = pixel(a, 25, 20, 2), shown = pixel(b, 25, 20, 2), full = 255 * film_colour.b;
  EXPECT_GT(std::abs(shown - bed), 3.0) << "the film is drawn";
  EXPECT_LT(std::abs(shown - bed), 0.6 * std::abs(full - bed)) << "but faded towards the bed";
  // Dry: the bed, untouched.
  for (int c = 0; c < 3; ++c) EXPECT_EQ(pixel(b, 35, 20, c), pixel(a, 35, 20, c));
}

TEST_F(Headless, SpeedColoursFollowTheReportsSpeedLegendNotTheDepth) {
  // Straight down on 0.5 m of water everywhere west of x = 30 m, flowing at 0.4, 1.2 and 1.8 m/s in
  // three bands: each band takes the report's speed colour of its speed; the depth does not matter.
  const int n = 40;
  const terrain::Terrain t = plane(n, 1.0);
  RenderOptions opt;
  opt.water_colours = WaterColours::Speed;
  SceneRenderer r(t, default_environment(), opt);
  const OrbitCamera top = top_down(20, 20, 20);
  core::Grid<float> depth(n, n, 0.0f), speed(n, n, 0.0f);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < 30; ++i) {
      depth.at(i, j) = 0.5f;
      speed.at(i, j) = i < 10 ? 0.4f : (i < 20 ? 1.2f : 1.8f);
    }
  speed.at(35, 20) = 9.0f;  // a fast dry cell: not water, so it does not raise the legend's top
  const int w = 200, h = 200;
  FrameData wet;
  wet.depth = &depth;
  wet.speed = &speed;
  const auto b = render(r, wet, top, w, h);
  EXPECT_DOUBLE_EQ(r.speed_top(), report::nice_ceiling(1.8)) << "the automatic top is a round ceiling of the fastest wet cell";
  auto pixel = [&](double east_m, double south_m, int c) {
    const int x = static_cast<int>(east_m / 40.0 * w), y = static_cast<int>(south_m / 40.0 * h);
    return static_cast<double>(b[4 * (static_cast<std::size_t>(y) * w + x) + c]);
  };
  const std::vector<report::RampStop> ramp = report::scaled(report::speed_ramp(), 0.0, r.speed_top());
  const double east[] = {5.0, 15.0, 25.0}, v[] = {0.4, 1.2, 1.8};
  for (int k = 0; k < 3; ++k) {
    const report::Rgb expected = report::ramp_colour(ramp, v[k]);
    EXPECT_NEAR(pixel(east[k], 20, 0), 255 * expected.r, 8) << "red at " << v[k] << " m/s";
    EXPECT_NEAR(pixel(east[k], 20, 1), 255 * expected.g, 8) << "green at " << v[k] << " m/s";
    EXPECT_NEAR(pixel(east[k], 20, 2), 255 * expected.b, 8) << "blue at " << v[k] << " m/s";
  }
  // The three bands differ (the same depth in each), and a frame without the speed is refused.
  EXPECT_GT(std::abs(pixel(5, 20, 1) - pixel(25, 20, 1)) + std::abs(pixel(5, 20, 2) - pixel(25, 20, 2)), 40.0);
  FrameData no_speed;
  no_speed.depth = &depth;
  EXPECT_THROW((void)render(r, no_speed, top, w, h), Error);
}

TEST_F(Headless, ALandscapesRainIsThinnedToAVeilNotAWall) {
  // 40,000 drops over a 400 m plane seen whole: at the least streak size (0.8 x 6 pixels at the
  // target) all of them wall the plane off; thinned to rain_coverage = 0.2 of the frame's pixels
  // (about 2,400 streaks of 4.8 pixels here), they change well under half as many pixels, are still
  // many streaks, and the same drops each frame.
  const terrain::Terrain t = plane(40, 10.0);
  std::vector<float> xyz, vel;
  for (int k = 0; k < 40000; ++k) {
    xyz.insert(xyz.end(), {2.0f + 0.01f * static_cast<float>(k % 200) * 198.0f, 2.0f + 0.01f * static_cast<float>(k / 200) * 198.0f,
                           5.0f + 0.001f * static_cast<float>(k % 997)});
    vel.insert(vel.end(), {0.0f, 0.0f, -6.5f});
  }
  FrameData dry, rain;
  rain.drop_xyz = &xyz;
  rain.drop_velocity = &vel;
  const int w = 320, h = 180;
  auto covered = [&](double coverage, std::size_t& drawn) {
    RenderOptions opt;
    opt.rain_coverage = coverage;
    SceneRenderer r(t, default_environment(), opt);
    OrbitCamera cam;
    cam.target = r.centre();
    cam.distance = 1.9 * r.radius();
    const auto a = render(r, dry, cam, w, h);
    const auto b = render(r, rain, cam, w, h);
    drawn = r.drawn_drops();
    const auto again = render(r, rain, cam, w, h);
    EXPECT_EQ(b, again) << "the same drops are drawn each frame";
    std::size_t changed = 0;
    for (std::size_t p = 0; p < static_cast<std::size_t>(w) * h; ++p) changed += differs(a, b, p);
    return static_cast<double>(changed) / (w * h);
  };
  std::size_t all = 0, thinned = 0;
  const double wall = covered(0, all), veil = covered(0.2, thinned);
  std::printf("rain over the frame: every drop %.2f of the pixels (%zu streaks), thinned %.2f (%zu streaks)\n", wall, all, veil, thinned);
  EXPECT_EQ(all, 40000u);
  EXPECT_GT(wall, 0.15) << "every drop at the least streak size: a wall over the plane (a fifth of the frame)";
  EXPECT_LT(veil, 0.6 * wall);
  EXPECT_GT(thinned, 500u) << "thinned, it is still rain";
  EXPECT_LT(thinned, 20000u);
}

TEST(CameraPath, InterpolatesBetweenItsKeysAndHoldsAtTheEnds) {
  // No GL: the path's camera at a time, against the keys by hand.
  const CameraPath path({{0, 0, 30, 0, 0, 0}, {100, 180, 50, 400, 20, -10}, {200, 360, 50, 400, 20, -10}});
  OrbitCamera framed;
  framed.target = Eigen::Vector3d(5, 6, 7);
  framed.distance = 1;
  auto framing = [](const OrbitCamera&) { return 1000.0; };
  const OrbitCamera before = path.at(-5, framed, framing), mid = path.at(50, framed, framing), turn = path.at(150, framed, framing),
                    after = path.at(1e9, framed, framing);
  EXPECT_DOUBLE_EQ(before.azimuth_deg, 0);
  EXPECT_DOUBLE_EQ(before.distance, 1000) << "distance 0: the distance that frames the DEM";
  EXPECT_DOUBLE_EQ(mid.azimuth_deg, 90);
  EXPECT_DOUBLE_EQ(mid.elevation_deg, 40);
  EXPECT_DOUBLE_EQ(mid.distance, 700);
  EXPECT_TRUE(mid.target.isApprox(Eigen::Vector3d(15, 1, 7))) << mid.target.transpose();
  EXPECT_DOUBLE_EQ(turn.azimuth_deg, 270) << "the azimuth goes on turning past 180, as the keys say";
  EXPECT_DOUBLE_EQ(after.azimuth_deg, 360);
  EXPECT_TRUE(after.target.isApprox(Eigen::Vector3d(25, -4, 7)));
  EXPECT_THROW(CameraPath({}), ConfigError);
  EXPECT_THROW(CameraPath({{0, 0, 30, 0, 0, 0}, {0, 10, 30, 0, 0, 0}}), ConfigError) << "times must increase";
  EXPECT_THROW(CameraPath({{0, 0, 95, 0, 0, 0}}), ConfigError) << "elevation above 89 degrees";
}

TEST(Picking, APixelGivesBackTheCellDrawnThere) {
  // No GL needed: the renderer's ray march against the camera's projection. Each cell centre projected
  // to the screen and picked back gives that cell (or a neighbour, where the ray grazes the slope);
  // a pixel of sky gives none.
  const int n = 40;
  terrain::Terrain t = plane(n, 10.0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) t.elevation.at(i, j) = 100.0f + 5.0f * std::sin(0.3f * static_cast<float>(i)) * std::cos(0.2f * static_cast<float>(j));
  std::unique_ptr<GlContext> context;
  try {
    context = make_headless_context();
  } catch (const std::exception& e) {
    GTEST_SKIP() << "no headless OpenGL here (the renderer needs a context): " << e.what();
  }
  RenderOptions opt;
  opt.vertical_exaggeration = 3;
  SceneRenderer r(t, default_environment(), opt);
  OrbitCamera cam;
  cam.target = r.centre();
  cam.distance = 1.9 * r.radius();
  const double aspect = 16.0 / 9.0;
  const Eigen::Matrix4f vp = cam.view_projection(aspect);
  int tested = 0;
  for (const auto& [ix, iy] : std::vector<std::pair<int, int>>{{20, 20}, {10, 12}, {30, 25}, {5, 35}, {33, 6}}) {
    const Eigen::Vector3f w = r.world((ix + 0.5) * t.dx, (iy + 0.5) * t.dy, t.elevation.at(ix, iy));
    const Eigen::Vector4f p = vp * Eigen::Vector4f(w.x(), w.y(), w.z(), 1.0f);
    const double nx = p.x() / p.w(), ny = p.y() / p.w();
    if (std::abs(nx) > 1 || std::abs(ny) > 1) continue;  // off screen
    int px = -1, py = -1;
    ASSERT_TRUE(r.pick_cell(cam, nx, ny, aspect, px, py)) << ix << ", " << iy;
    EXPECT_LE(std::abs(px - ix), 1) << "cell (" << ix << ", " << iy << ") picked as (" << px << ", " << py << ")";
    EXPECT_LE(std::abs(py - iy), 1) << "cell (" << ix << ", " << iy << ") picked as (" << px << ", " << py << ")";
    ++tested;
  }
  EXPECT_GE(tested, 4);
  int px = 0, py = 0;
  EXPECT_FALSE(r.pick_cell(cam, 0.0, 0.98, aspect, px, py)) << "the top of the frame is sky";
}

TEST_F(Headless, ADrapedImageColoursTheTerrainWhereItLies) {
  // Straight down on a plane: the west half draped red, the east half blue. Each half's pixels take
  // its colour times the same hillshade (the plane has one slope), so the red/blue ratios mirror.
  const int n = 40;
  const terrain::Terrain t = plane(n, 1.0);
  SceneRenderer r(t, default_environment(), {});
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(n) * n * 3);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      std::uint8_t* c = rgb.data() + 3 * (static_cast<std::size_t>(j) * n + i);
      c[0] = i < n / 2 ? 200 : 30;
      c[1] = 30;
      c[2] = i < n / 2 ? 30 : 200;
    }
  const OrbitCamera top = top_down(20, 20, 20);
  const int w = 200, h = 200;
  const auto before = render(r, FrameData{}, top, w, h);
  r.set_drape(rgb);
  const auto after = render(r, FrameData{}, top, w, h);
  auto at = [&](const std::vector<std::uint8_t>& img, double east_m, int c) {
    return static_cast<double>(img[4 * (static_cast<std::size_t>(h / 2) * w + static_cast<std::size_t>(east_m / 40.0 * w)) + c]);
  };
  EXPECT_GT(at(after, 8, 0), 2.0 * at(after, 8, 2)) << "red in the west";
  EXPECT_GT(at(after, 32, 2), 2.0 * at(after, 32, 0)) << "blue in the east";
  EXPECT_NEAR(at(after, 8, 0), at(after, 32, 2), 3.0) << "the same light on both halves";
  EXPECT_NE(at(before, 8, 0), at(after, 8, 0)) << "the drape replaced the elevation ramp";
  EXPECT_THROW(r.set_drape(std::vector<std::uint8_t>(10)), Error);
}

TEST_F(Headless, TheSunCastsTheShadowOfARidge) {
  // A ridge 10 m high running north-south across a flat plane, the sun from the north-west at 45
  // degrees: the flat ground just east of the ridge (within about 7 m, the shadow's reach east) lies in
  // its shadow and is darker than the same flat ground west of it; far east it is lit again.
  const int n = 60;
  terrain::Terrain t = plane(n, 1.0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) t.elevation.at(i, j) = 100.0f + (i == 30 ? 10.0f : 0.0f);
  SceneRenderer r(t, default_environment(), {});
  const OrbitCamera top = top_down(30, 30, 30);
  const int w = 240, h = 240;
  const auto img = render(r, FrameData{}, top, w, h);
  auto mean = [&](double east0, double east1) {
    double sum = 0;
    int count = 0;
    for (int y = h / 4; y < 3 * h / 4; ++y)
      for (int x = static_cast<int>(east0 / 60 * w); x < static_cast<int>(east1 / 60 * w); ++x, ++count)
        for (int c = 0; c < 3; ++c) sum += img[4 * (static_cast<std::size_t>(y) * w + x) + c];
    return sum / count;
  };
  const double west = mean(22, 28), shadow = mean(32.5, 35.5), far_east = mean(45, 55);
  EXPECT_LT(shadow, 0.7 * west) << "the ground in the ridge's shadow is darker";
  EXPECT_NEAR(far_east, west, 0.05 * west) << "beyond the shadow the flat is lit as in the west";
}

TEST_F(Headless, RainStaysVisibleAtLandscapeScale) {
  // 300 drops 10 m over a 400 m plane seen whole: a 2 mm drop x 40 is 8 cm, a twentieth of a pixel
  // here, so each streak is drawn at least 0.8 pixels wide and 6 long; together they change well over
  // a pixel per drop.
  const terrain::Terrain t = plane(40, 10.0);
  SceneRenderer r(t, default_environment(), {});
  OrbitCamera cam;
  cam.target = r.centre();
  cam.distance = 1.9 * r.radius();
  std::vector<float> xyz, vel;
  for (int k = 0; k < 300; ++k) {
    xyz.insert(xyz.end(), {50.0f + 10.0f * static_cast<float>(k % 30), 100.0f + 20.0f * static_cast<float>(k / 30), 12.0f});
    vel.insert(vel.end(), {0.0f, 0.0f, -6.5f});
  }
  FrameData dry, rain;
  rain.drop_xyz = &xyz;
  rain.drop_velocity = &vel;
  const int w = 320, h = 180;
  const auto a = render(r, dry, cam, w, h);
  const auto b = render(r, rain, cam, w, h);
  std::size_t changed = 0;
  for (std::size_t p = 0; p < static_cast<std::size_t>(w) * h; ++p) changed += differs(a, b, p);
  EXPECT_GT(changed, 300u) << "pixels the rain changed";
}
