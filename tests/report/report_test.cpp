// The report's parts, read back independently: quicklook PNGs through GDAL's PNG driver, QGIS styles
// and SVG plots through GDAL's XML parser (cpl_minixml), base64 against RFC 4648's test vectors. The
// whole page in a browser: tests/report/check_report_in_browser.py on the demo run.
#include <cpl_minixml.h>
#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <string>

#include "report/html_report.hpp"
#include "report/palettes.hpp"
#include "report/qgis_style.hpp"
#include "report/quicklook.hpp"

using namespace rainflood;

namespace {

struct Rgb8 {
  int r, g, b;
};

/// A PNG in memory, opened by GDAL's PNG driver.
class PngReadBack {
public:
  explicit PngReadBack(const std::vector<std::uint8_t>& png) {
    m_path = std::filesystem::temp_directory_path() / ("rainflood_report_test_" + std::to_string(::getpid()) + ".png");
    std::ofstream(m_path, std::ios::binary).write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
    GDALAllRegister();
    m_ds.reset(static_cast<GDALDataset*>(GDALOpen(m_path.c_str(), GA_ReadOnly)));
  }
  ~PngReadBack() {
    m_ds.reset();
    std::filesystem::remove(m_path);
  }
  PngReadBack(const PngReadBack&) = delete;
  PngReadBack& operator=(const PngReadBack&) = delete;
  [[nodiscard]] GDALDataset* ds() const { return m_ds.get(); }
  [[nodiscard]] Rgb8 at(int px, int py) const {
    int v[3] = {0, 0, 0};
    for (int b = 0; b < 3; ++b) {
      unsigned char c = 0;
      EXPECT_EQ(m_ds->GetRasterBand(b + 1)->RasterIO(GF_Read, px, py, 1, 1, &c, 1, 1, GDT_Byte, 0, 0, nullptr), CE_None);
      v[b] = c;
    }
    return {v[0], v[1], v[2]};
  }

private:
  std::filesystem::path m_path;
  std::unique_ptr<GDALDataset> m_ds;
};

Rgb8 to8(const report::Rgb& c, double light) {
  auto b = [&](double v) { return static_cast<int>(std::lround(std::clamp(v * light, 0.0, 1.0) * 255.0)); };
  return {b(c.r), b(c.g), b(c.b)};
}

void expect_near(const Rgb8& got, const Rgb8& want, const std::string& what) {
  EXPECT_NEAR(got.r, want.r, 1) << what;
  EXPECT_NEAR(got.g, want.g, 1) << what;
  EXPECT_NEAR(got.b, want.b, 1) << what;
}

// On flat ground the hillshade is sin(45 deg) everywhere: the map's light is 0.55 + 0.45 sin(45 deg).
const double k_flat_shade = std::sin(M_PI / 4);
const double k_flat_light = 0.55 + 0.45 * k_flat_shade;

struct FlatScene {
  core::Grid<float> elevation{40, 30, 100.0f};
  core::Grid<float> values{40, 30, 0.0f};
  report::MapFrame frame{&elevation, 5.0, 5.0, "WGS 84 / UTM zone 33N (EPSG:32633)"};
};

using XmlPtr = std::unique_ptr<CPLXMLNode, decltype(&CPLDestroyXMLNode)>;

/// `text` parsed by GDAL's XML parser (null if it is not well-formed).
XmlPtr parse_xml(const std::string& text) { return {CPLParseXMLString(text.c_str()), CPLDestroyXMLNode}; }

/// The attribute `name` of every <item> child of a colour ramp shader, in order (`missing` where absent).
std::vector<std::string> item_attribute(const CPLXMLNode* shader, const char* name, const char* missing = "") {
  std::vector<std::string> out;
  for (const CPLXMLNode* n = shader->psChild; n; n = n->psNext)
    if (n->eType == CXT_Element && std::string(n->pszValue) == "item") out.emplace_back(CPLGetXMLValue(n, name, missing));
  return out;
}

/// The picture pixel at the centre of grid cell (ix, iy).
std::pair<int, int> pixel_of(const report::Quicklook& q, int ix, int iy) {
  return {q.map_x + static_cast<int>((ix + 0.5) / q.cells_per_px), q.map_y + static_cast<int>((iy + 0.5) / q.cells_per_px)};
}

}  // namespace

TEST(Report, Base64MatchesRfc4648) {
  auto b64 = [](const std::string& s) { return report::base64(std::vector<std::uint8_t>(s.begin(), s.end())); };
  EXPECT_EQ(b64(""), "");
  EXPECT_EQ(b64("f"), "Zg==");
  EXPECT_EQ(b64("fo"), "Zm8=");
  EXPECT_EQ(b64("foo"), "Zm9v");
  EXPECT_EQ(b64("foob"), "Zm9vYg==");
  EXPECT_EQ(b64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(b64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(report::base64({0xff, 0xfe, 0x00}), "//4A");
}

TEST(Report, HtmlEscapesMarkup) {
  EXPECT_EQ(report::html_escape("a<b & \"c\" 'd'>"), "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&gt;");
}

TEST(Report, QuicklookColoursWetCellsByTheRampAndShowsReliefElsewhere) {
  FlatScene s;
  for (int iy = 0; iy < 30; ++iy)
    for (int ix = 0; ix < 20; ++ix) s.values.at(ix, iy) = 0.5f;  // west half 0.5 m deep
  s.elevation.at(35, 25) = NAN;                                     // one nodata cell
  const auto ramp = report::scaled(report::depth_ramp(), 0.0, 1.0);
  const report::QuicklookSpec spec{"Maximum water depth", "m", 1.0, 0.05, ramp, {}};
  const report::Quicklook q = report::render_quicklook(s.frame, s.values, spec);
  PngReadBack png(q.png);
  ASSERT_NE(png.ds(), nullptr) << "GDAL cannot open the quicklook as PNG";
  EXPECT_EQ(png.ds()->GetRasterXSize(), report::png_size(q.png).first);
  EXPECT_EQ(png.ds()->GetRasterYSize(), report::png_size(q.png).second);
  ASSERT_GE(png.ds()->GetRasterCount(), 3);
  EXPECT_LE(q.map_x + q.map_w, png.ds()->GetRasterXSize());
  EXPECT_LE(q.map_y + q.map_h, png.ds()->GetRasterYSize());
  EXPECT_NEAR(q.map_w * q.cells_per_px, 40, 0.5);
  EXPECT_NEAR(q.map_h * q.cells_per_px, 30, 0.5);
  const auto [wx, wy] = pixel_of(q, 5, 15);
  expect_near(png.at(wx, wy), to8(report::ramp_colour(ramp, 0.5), k_flat_light), "a wet cell");
  const auto [dx, dy] = pixel_of(q, 30, 15);
  const double grey = 0.35 + 0.6 * k_flat_shade;
  expect_near(png.at(dx, dy), to8({grey, grey * 0.99, grey * 0.96}, 1.0), "a dry cell");
  const auto [nx, ny] = pixel_of(q, 35, 25);
  expect_near(png.at(nx, ny), to8({0.93, 0.93, 0.93}, 1.0), "a nodata cell");
}

TEST(Report, QuicklookPutsEachHazardRatingInItsClass) {
  FlatScene s;
  const float ratings[4] = {0.5f, 1.0f, 1.5f, 3.0f};
  for (int iy = 0; iy < 30; ++iy)
    for (int ix = 0; ix < 40; ++ix) s.values.at(ix, iy) = ratings[ix / 10];
  const auto classes = report::hazard_classes();
  ASSERT_EQ(classes.size(), 4u);
  const report::Quicklook q = report::render_quicklook(s.frame, s.values, {"Flood hazard rating", "m2/s", 1.0, 0.0, {}, classes});
  PngReadBack png(q.png);
  ASSERT_NE(png.ds(), nullptr);
  for (int k = 0; k < 4; ++k) {
    const auto [px, py] = pixel_of(q, 10 * k + 5, 10);
    expect_near(png.at(px, py), to8(classes[static_cast<std::size_t>(k)].colour, k_flat_light), "HR = " + std::to_string(ratings[k]));
  }
}

TEST(Report, QgisStyleIsXmlNamingBandOneAndTheRange) {
  report::RasterStyle style;
  style.unit = "m";
  style.minimum = 0;
  style.maximum = 2.5;
  style.transparent_at_or_below = 0;
  style.ramp = report::depth_ramp();
  const std::string qml = report::qgis_raster_style(style);
  const XmlPtr root = parse_xml(qml);
  ASSERT_NE(root, nullptr) << qml;
  const CPLXMLNode* renderer = CPLGetXMLNode(root.get(), "=qgis.pipe.rasterrenderer");
  ASSERT_NE(renderer, nullptr) << qml;
  EXPECT_STREQ(CPLGetXMLValue(renderer, "type", ""), "singlebandpseudocolor");
  EXPECT_STREQ(CPLGetXMLValue(renderer, "band", ""), "1");
  EXPECT_DOUBLE_EQ(std::atof(CPLGetXMLValue(renderer, "classificationMin", "nan")), 0.0);
  EXPECT_DOUBLE_EQ(std::atof(CPLGetXMLValue(renderer, "classificationMax", "nan")), 2.5);
  const CPLXMLNode* shader = CPLGetXMLNode(renderer, "rastershader.colorrampshader");
  ASSERT_NE(shader, nullptr);
  EXPECT_STREQ(CPLGetXMLValue(shader, "colorRampType", ""), "INTERPOLATED");
  std::vector<double> values;
  for (const auto& v : item_attribute(shader, "value", "nan")) values.push_back(std::atof(v.c_str()));
  const std::vector<std::string> alphas = item_attribute(shader, "alpha");
  // The dry item (transparent at 0), then the ramp's stops above 0 over [0, 2.5].
  ASSERT_EQ(values.size(), report::depth_ramp().size());
  EXPECT_EQ(alphas.front(), "0");
  EXPECT_DOUBLE_EQ(values.front(), 0.0);
  EXPECT_DOUBLE_EQ(values.back(), 2.5);
  EXPECT_TRUE(std::is_sorted(values.begin(), values.end()));
}

TEST(Report, HazardStyleHasTheRatingClassesAndAnOpenLastClass) {
  report::RasterStyle style;
  style.classes = report::hazard_classes();
  style.maximum = 3;
  const std::string qml = report::qgis_raster_style(style);
  const XmlPtr root = parse_xml(qml);
  ASSERT_NE(root, nullptr) << qml;
  const CPLXMLNode* shader = CPLGetXMLNode(root.get(), "=qgis.pipe.rasterrenderer.rastershader.colorrampshader");
  ASSERT_NE(shader, nullptr) << qml;
  EXPECT_STREQ(CPLGetXMLValue(shader, "colorRampType", ""), "DISCRETE");
  const std::vector<std::string> values = item_attribute(shader, "value");
  EXPECT_EQ(values, (std::vector<std::string>{"0.75", "1.25", "2", "inf"}));
}

TEST(Report, PlotIsWellFormedSvgWithOneLinePerSeries) {
  report::Plot p{"Water balance", "volume [m3]", {0, 600, 1200, 1800}, {}};
  p.lines.push_back({"rain in", {0, 10, 20, 30}, "#1f77b4"});
  p.lines.push_back({"held", {0, 8, NAN, 25}, "#2ca02c"});
  const std::string svg = report::plot_svg(p);
  const XmlPtr root = parse_xml(svg);
  ASSERT_NE(root, nullptr) << svg;
  int lines = 0;
  std::vector<std::string> points;
  for (const CPLXMLNode* n = root->psChild; n; n = n->psNext)
    if (n->eType == CXT_Element && std::string(n->pszValue) == "polyline") {
      ++lines;
      points.emplace_back(CPLGetXMLValue(n, "points", ""));
    }
  EXPECT_EQ(lines, 2);
  // Four points for the full series; the NaN is left out of the second.
  auto count = [](const std::string& s) { return std::count(s.begin(), s.end(), ','); };
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(count(points[0]), 4);
  EXPECT_EQ(count(points[1]), 3);
  EXPECT_NE(svg.find("time since the run start [min]"), std::string::npos);
}

TEST(Report, NiceCeilingRoundsUpToOneTwoTwoAndAHalfOrFive) {
  EXPECT_DOUBLE_EQ(report::nice_ceiling(0.83), 1.0);
  EXPECT_DOUBLE_EQ(report::nice_ceiling(1.2), 2.0);
  EXPECT_DOUBLE_EQ(report::nice_ceiling(2.2), 2.5);
  EXPECT_DOUBLE_EQ(report::nice_ceiling(3.07), 5.0);
  EXPECT_DOUBLE_EQ(report::nice_ceiling(5.0), 5.0);
  EXPECT_DOUBLE_EQ(report::nice_ceiling(0.0), 1.0);
}
