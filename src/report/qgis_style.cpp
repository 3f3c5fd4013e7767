#include "report/qgis_style.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "report/html_report.hpp"

namespace rainflood::report {
namespace {

std::string value_text(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string label_text(double v, const std::string& unit) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.3g %s", v, unit.c_str());
  return buf;
}

}  // namespace

std::string hex_colour(const Rgb& c) {
  auto byte = [](double v) { return static_cast<int>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); };
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", byte(c.r), byte(c.g), byte(c.b));
  return buf;
}

std::string qgis_raster_style(const RasterStyle& style) {
  const bool classified = !style.classes.empty();
  std::ostringstream s;
  s << "<!DOCTYPE qgis PUBLIC 'http://mrcc.com/qgis.dtd' 'SYSTEM'>\n"
    << "<qgis version=\"3.28.0\" styleCategories=\"Symbology\" hasScaleBasedVisibilityFlag=\"0\">\n"
    << "  <pipe>\n"
    << "    <rasterrenderer type=\"singlebandpseudocolor\" band=\"1\" opacity=\"1\" alphaBand=\"-1\" nodataColor=\"\" classificationMin=\""
    << value_text(style.minimum) << "\" classificationMax=\"" << value_text(style.maximum) << "\">\n"
    << "      <rasterTransparency/>\n"
    << "      <minMaxOrigin>\n        <limits>None</limits>\n        <extent>WholeRaster</extent>\n"
    << "        <statAccuracy>Exact</statAccuracy>\n      </minMaxOrigin>\n"
    << "      <rastershader>\n"
    << "        <colorrampshader colorRampType=\"" << (classified ? "DISCRETE" : "INTERPOLATED")
    << "\" classificationMode=\"" << (classified ? 2 : 1) << "\" clip=\"0\" minimumValue=\"" << value_text(style.minimum)
    << "\" maximumValue=\"" << value_text(style.maximum) << "\" labelPrecision=\"3\">\n";
  if (classified) {
    if (style.transparent_at_or_below >= style.minimum)
      s << "          <item value=\"" << value_text(style.transparent_at_or_below) << "\" label=\"dry\" color=\""
        << hex_colour(style.classes.front().colour) << "\" alpha=\"0\"/>\n";
    for (const auto& k : style.classes)
      s << "          <item value=\"" << value_text(k.upper) << "\" label=\"" << html_escape(k.label) << "\" color=\""
        << hex_colour(k.colour) << "\" alpha=\"255\"/>\n";
  } else {
    const double span = style.maximum - style.minimum;
    if (style.transparent_at_or_below >= style.minimum)
      s << "          <item value=\"" << value_text(style.transparent_at_or_below) << "\" label=\"dry\" color=\""
        << hex_colour(style.ramp.front().colour) << "\" alpha=\"0\"/>\n";
    for (const auto& stop : style.ramp) {
      const double v = style.minimum + stop.value * span;
      if (v <= style.transparent_at_or_below) continue;
      s << "          <item value=\"" << value_text(v) << "\" label=\"" << html_escape(label_text(v, style.unit)) << "\" color=\""
        << hex_colour(stop.colour) << "\" alpha=\"255\"/>\n";
    }
  }
  s << "        </colorrampshader>\n      </rastershader>\n    </rasterrenderer>\n"
    << "    <brightnesscontrast brightness=\"0\" contrast=\"0\" gamma=\"1\"/>\n"
    << "    <huesaturation saturation=\"0\" grayscaleMode=\"0\" colorizeOn=\"0\"/>\n"
    << "    <rasterresampler maxOversampling=\"2\"/>\n"
    << "  </pipe>\n  <blendMode>0</blendMode>\n</qgis>\n";
  return s.str();
}

}  // namespace rainflood::report
