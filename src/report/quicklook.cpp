#include "report/quicklook.hpp"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include "core/error.hpp"

namespace rainflood::report {
namespace {

constexpr int k_margin = 16;      // [px] around everything
constexpr int k_title_h = 34;     // [px] title band above the map
constexpr int k_legend_w = 330;   // [px] legend panel right of the map
constexpr int k_footer_h = 58;    // [px] scale bar and CRS below the map
constexpr int k_map_box = 760;    // [px] the map fits in a square of this side
constexpr int k_map_min = 420;    // [px] small DEMs are enlarged to at least this width or height
constexpr const char* k_font = "DejaVu Sans";

using SurfacePtr = std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)>;
using ContextPtr = std::unique_ptr<cairo_t, decltype(&cairo_destroy)>;

/// Lambertian hillshade (Horn's gradient; sun from the north-west, 45 degrees up), 0..1; NaN at nodata.
core::Grid<float> hillshade(const core::Grid<float>& z, double dx, double dy) {
  core::Grid<float> out(z.nx, z.ny, std::numeric_limits<float>::quiet_NaN());
  const double altitude = M_PI / 4, azimuth = 315.0 * M_PI / 180.0;
  auto at = [&](int ix, int iy, float centre) {
    ix = std::clamp(ix, 0, z.nx - 1);
    iy = std::clamp(iy, 0, z.ny - 1);
    const float v = z.at(ix, iy);
    return std::isfinite(v) ? static_cast<double>(v) : static_cast<double>(centre);
  };
  for (int iy = 0; iy < z.ny; ++iy)
    for (int ix = 0; ix < z.nx; ++ix) {
      const float c = z.at(ix, iy);
      if (!std::isfinite(c)) continue;
      const double gx = ((at(ix + 1, iy - 1, c) + 2 * at(ix + 1, iy, c) + at(ix + 1, iy + 1, c)) -
                         (at(ix - 1, iy - 1, c) + 2 * at(ix - 1, iy, c) + at(ix - 1, iy + 1, c))) / (8 * dx);
      // Rows run south, so north is -iy.
      const double gy = ((at(ix - 1, iy - 1, c) + 2 * at(ix, iy - 1, c) + at(ix + 1, iy - 1, c)) -
                         (at(ix - 1, iy + 1, c) + 2 * at(ix, iy + 1, c) + at(ix + 1, iy + 1, c))) / (8 * dy);
      // Sun vector (east, north, up) against the surface normal (-gx, -gy, 1).
      const double le = std::sin(azimuth) * std::cos(altitude), ln = std::cos(azimuth) * std::cos(altitude);
      const double shade = (-gx * le - gy * ln + std::sin(altitude)) / std::sqrt(1 + gx * gx + gy * gy);
      out.at(ix, iy) = static_cast<float>(std::clamp(shade, 0.0, 1.0));
    }
  return out;
}

std::uint32_t pack(double r, double g, double b) {
  auto byte = [](double v) { return static_cast<std::uint32_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); };
  return 0xff000000u | (byte(r) << 16) | (byte(g) << 8) | byte(b);
}

void set_rgb(cairo_t* cr, const Rgb& c) { cairo_set_source_rgb(cr, c.r, c.g, c.b); }

/// A filled box with a thin dark outline.
void outlined_box(cairo_t* cr, double x, double y, double w, double h, const Rgb& fill) {
  cairo_rectangle(cr, x, y, w, h);
  set_rgb(cr, fill);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_set_line_width(cr, 1);
  cairo_stroke(cr);
}

void text(cairo_t* cr, double x, double y, const std::string& s, double size, bool bold = false, double align = 0.0) {
  cairo_select_font_face(cr, k_font, CAIRO_FONT_SLANT_NORMAL, bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  cairo_move_to(cr, x - align * e.x_advance, y);
  cairo_show_text(cr, s.c_str());
}

std::string number(double v, double step) {
  const int decimals = step >= 1 ? 0 : std::min(3, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

/// 1, 2 or 5 x 10^k, at most `x`.
double nice_floor(double x) {
  const double p = std::pow(10.0, std::floor(std::log10(x)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * p <= x) return m * p;
  return p;
}

void draw_continuous_legend(cairo_t* cr, const QuicklookSpec& spec, double x, double y, double bar_h) {
  const double lo = spec.ramp.front().value, hi = spec.ramp.back().value;
  const double bar_w = 26;
  cairo_pattern_t* grad = cairo_pattern_create_linear(0, y + bar_h, 0, y);
  for (const auto& s : spec.ramp) cairo_pattern_add_color_stop_rgb(grad, (s.value - lo) / (hi - lo), s.colour.r, s.colour.g, s.colour.b);
  cairo_rectangle(cr, x, y, bar_w, bar_h);
  cairo_set_source(cr, grad);
  cairo_fill_preserve(cr);
  cairo_pattern_destroy(grad);
  cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
  cairo_set_line_width(cr, 1);
  cairo_stroke(cr);
  const double step = nice_floor((hi - lo) / 4);
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) {
    const double py = y + bar_h * (1 - (v - lo) / (hi - lo));
    cairo_move_to(cr, x + bar_w, py);
    cairo_line_to(cr, x + bar_w + 6, py);
    cairo_stroke(cr);
    text(cr, x + bar_w + 10, py + 5, number(v, step) + " " + spec.unit, 13);
  }
}

void draw_class_legend(cairo_t* cr, const QuicklookSpec& spec, double x, double y) {
  double py = y;
  for (auto it = spec.classes.rbegin(); it != spec.classes.rend(); ++it) {
    outlined_box(cr, x, py, 22, 16, it->colour);
    text(cr, x + 30, py + 13, it->label, 12);
    py += 26;
  }
}

void draw_scale_bar(cairo_t* cr, double x, double y, double metres_per_px, double map_w_px) {
  const double metres = nice_floor(0.3 * map_w_px * metres_per_px);
  const double len = metres / metres_per_px;
  for (int k = 0; k < 4; ++k) outlined_box(cr, x + k * len / 4, y, len / 4, 7, k % 2 == 0 ? Rgb{0.1, 0.1, 0.1} : Rgb{1, 1, 1});
  text(cr, x, y + 22, "0", 12, false, 0.5);
  text(cr, x + len, y + 22, metres >= 1000 ? number(metres / 1000, 1) + " km" : number(metres, 1) + " m", 12, false, 0.5);
}

void draw_north_arrow(cairo_t* cr, double cx, double top) {
  cairo_move_to(cr, cx, top);
  cairo_line_to(cr, cx + 9, top + 24);
  cairo_line_to(cr, cx, top + 18);
  cairo_line_to(cr, cx - 9, top + 24);
  cairo_close_path(cr);
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_set_line_width(cr, 1.5);
  cairo_stroke(cr);
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  text(cr, cx, top + 40, "N", 14, true, 0.5);
}

cairo_status_t append_bytes(void* closure, const unsigned char* data, unsigned int length) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(closure);
  out->insert(out->end(), data, data + length);
  return CAIRO_STATUS_SUCCESS;
}

}  // namespace

Quicklook render_quicklook(const MapFrame& frame, const core::Grid<float>& values, const QuicklookSpec& spec) {
  const core::Grid<float>& z = *frame.elevation;
  if (values.nx != z.nx || values.ny != z.ny || z.nx <= 0 || z.ny <= 0)
    throw Error("report: a quicklook's raster does not match the DEM grid");
  if (spec.classes.empty() && spec.ramp.size() < 2) throw Error("report: a quicklook needs a ramp of two stops or classes");
  // Map size: fit the box, and enlarge small DEMs.
  double scale = std::min(static_cast<double>(k_map_box) / z.nx, static_cast<double>(k_map_box) / z.ny);
  scale = std::max(scale, std::min(static_cast<double>(k_map_min) / std::max(z.nx, z.ny), 16.0));
  const int map_w = std::max(1, static_cast<int>(std::lround(z.nx * scale)));
  const int map_h = std::max(1, static_cast<int>(std::lround(z.ny * scale)));
  const int width = 2 * k_margin + map_w + 24 + k_legend_w;
  const int height = 2 * k_margin + k_title_h + map_h + k_footer_h;
  SurfacePtr surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height), cairo_surface_destroy);
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS) throw Error("report: cairo could not make a picture");
  ContextPtr cr(cairo_create(surface.get()), cairo_destroy);
  cairo_set_source_rgb(cr.get(), 1, 1, 1);
  cairo_paint(cr.get());
  cairo_surface_flush(surface.get());

  // The map, pixel by pixel (nearest cell): the value's colour shaded by the relief, else grey relief.
  const core::Grid<float> shade = hillshade(z, frame.cell_dx_m, frame.cell_dy_m);
  unsigned char* data = cairo_image_surface_get_data(surface.get());
  const int stride = cairo_image_surface_get_stride(surface.get());
  const int x0 = k_margin, y0 = k_margin + k_title_h;
  for (int py = 0; py < map_h; ++py) {
    const int iy = std::min(z.ny - 1, static_cast<int>((py + 0.5) / scale));
    auto* row = reinterpret_cast<std::uint32_t*>(data + static_cast<std::ptrdiff_t>(y0 + py) * stride) + x0;
    for (int px = 0; px < map_w; ++px) {
      const int ix = std::min(z.nx - 1, static_cast<int>((px + 0.5) / scale));
      const float s = shade.at(ix, iy);
      if (!std::isfinite(s)) {
        row[px] = pack(0.93, 0.93, 0.93);  // nodata
        continue;
      }
      const double light = 0.55 + 0.45 * s;
      const float v = values.at(ix, iy);
      if (!std::isfinite(v) || v <= spec.show_above) {
        const double grey = 0.35 + 0.6 * s;
        row[px] = pack(grey, grey * 0.99, grey * 0.96);
        continue;
      }
      Rgb c;
      if (spec.classes.empty()) {
        c = ramp_colour(spec.ramp, v * spec.value_scale);
      } else {
        c = spec.classes.back().colour;
        for (const auto& k : spec.classes)
          if (v <= k.upper) {
            c = k.colour;
            break;
          }
      }
      row[px] = pack(c.r * light, c.g * light, c.b * light);
    }
  }
  cairo_surface_mark_dirty(surface.get());

  cairo_t* g = cr.get();
  cairo_rectangle(g, x0 - 0.5, y0 - 0.5, map_w + 1, map_h + 1);
  cairo_set_source_rgb(g, 0.3, 0.3, 0.3);
  cairo_set_line_width(g, 1);
  cairo_stroke(g);
  cairo_set_source_rgb(g, 0.1, 0.1, 0.1);
  text(g, k_margin, k_margin + 22, spec.title, 19, true);
  draw_north_arrow(g, x0 + map_w - 22, y0 + 10);
  const double lx = x0 + map_w + 24;
  cairo_set_source_rgb(g, 0.1, 0.1, 0.1);
  text(g, lx, y0 + 14, spec.classes.empty() ? "Legend [" + spec.unit + "]" : "Legend", 14, true);
  if (spec.classes.empty()) draw_continuous_legend(g, spec, lx, y0 + 30, std::clamp(map_h - 60.0, 120.0, 300.0));
  else draw_class_legend(g, spec, lx, y0 + 30);
  const double metres_per_px = frame.cell_dx_m / scale;
  draw_scale_bar(g, x0, y0 + map_h + 14, metres_per_px, map_w);
  cairo_set_source_rgb(g, 0.25, 0.25, 0.25);
  char cell[64];
  std::snprintf(cell, sizeof cell, "%d x %d cells of %.3g x %.3g m", z.nx, z.ny, frame.cell_dx_m, frame.cell_dy_m);
  text(g, x0 + map_w, y0 + map_h + 22, cell, 12, false, 1.0);
  text(g, x0 + map_w, y0 + map_h + 42, "CRS: " + frame.crs, 12, false, 1.0);

  cairo_surface_flush(surface.get());
  Quicklook q;
  q.map_x = x0;
  q.map_y = y0;
  q.map_w = map_w;
  q.map_h = map_h;
  q.cells_per_px = 1.0 / scale;
  if (cairo_surface_write_to_png_stream(surface.get(), append_bytes, &q.png) != CAIRO_STATUS_SUCCESS)
    throw Error("report: cairo could not encode a PNG");
  return q;
}

std::pair<int, int> png_size(const std::vector<std::uint8_t>& png) {
  static const std::uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (png.size() < 24 || !std::equal(sig, sig + 8, png.begin())) return {0, 0};
  auto be32 = [&](std::size_t k) {
    return static_cast<int>((png[k] << 24) | (png[k + 1] << 16) | (png[k + 2] << 8) | png[k + 3]);
  };
  return {be32(16), be32(20)};
}

}  // namespace rainflood::report
