#include "report/html_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace rainflood::report {
namespace {

std::string fmt_number(double v, double step) {
  const int decimals = step >= 1 ? 0 : std::min(4, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

/// About `target` ticks covering [lo, hi]: a step of 1, 2 or 5 x 10^k.
double tick_step(double lo, double hi, int target) {
  const double raw = (hi - lo) / target;
  if (!(raw > 0)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw) return m * p;
  return 10 * p;
}

constexpr const char* k_style = R"(
body { font-family: "DejaVu Sans", "Helvetica", "Arial", sans-serif; margin: 24px auto; max-width: 1100px; color: #222; }
h1 { font-size: 24px; margin-bottom: 4px; }
h2 { font-size: 19px; margin-top: 32px; border-bottom: 1px solid #ccc; padding-bottom: 4px; }
.verdict { padding: 10px 14px; border-radius: 4px; font-weight: bold; margin: 12px 0; }
.ok { background: #e3f4e1; border: 1px solid #7bb672; }
.bad { background: #fbe3e1; border: 1px solid #d0736a; }
table.facts td { padding: 3px 14px 3px 0; vertical-align: top; }
table.facts td:first-child { color: #555; white-space: nowrap; }
figure { margin: 16px 0 28px 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 14px; color: #444; margin-top: 4px; }
pre { background: #f6f6f6; padding: 10px; overflow-x: auto; font-size: 13px; }
svg text { font-family: "DejaVu Sans", "Helvetica", "Arial", sans-serif; }
)";

// Marks every picture once the browser has decoded it (data-decoded, data-width, data-height), and the
// page once all are done (body data-pictures-decoded): a reader of the rendered page can check them.
constexpr const char* k_script = R"(
window.addEventListener('load', function () {
  var images = document.querySelectorAll('img');
  var good = 0;
  images.forEach(function (img) {
    var ok = img.complete && img.naturalWidth > 0 && img.naturalHeight > 0;
    img.setAttribute('data-decoded', ok ? 'yes' : 'no');
    img.setAttribute('data-width', String(img.naturalWidth));
    img.setAttribute('data-height', String(img.naturalHeight));
    if (ok) good++;
  });
  document.body.setAttribute('data-pictures-decoded', good + ' of ' + images.length);
});
)";

}  // namespace

std::string base64(const std::vector<std::uint8_t>& bytes) {
  static const char* k_alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t k = 0;
  for (; k + 2 < bytes.size(); k += 3) {
    const std::uint32_t v = (static_cast<std::uint32_t>(bytes[k]) << 16) | (static_cast<std::uint32_t>(bytes[k + 1]) << 8) | bytes[k + 2];
    for (int s = 18; s >= 0; s -= 6) out += k_alphabet[(v >> s) & 63];
  }
  if (k < bytes.size()) {
    std::uint32_t v = static_cast<std::uint32_t>(bytes[k]) << 16;
    if (k + 1 < bytes.size()) v |= static_cast<std::uint32_t>(bytes[k + 1]) << 8;
    out += k_alphabet[(v >> 18) & 63];
    out += k_alphabet[(v >> 12) & 63];
    out += k + 1 < bytes.size() ? k_alphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string html_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string plot_svg(const Plot& plot) {
  const double w = 720, h = 300, left = 78, right = 170, top = 34, bottom = 46;
  const double pw = w - left - right, ph = h - top - bottom;
  const double t_end = plot.time_s.empty() ? 1.0 : std::max(plot.time_s.back(), 1.0);
  const bool hours = t_end > 3 * 3600.0;
  const double t_unit = hours ? 3600.0 : 60.0;
  double y_hi = 0, y_lo = 0;
  for (const auto& l : plot.lines)
    for (double v : l.values)
      if (std::isfinite(v)) {
        y_hi = std::max(y_hi, v);
        y_lo = std::min(y_lo, v);
      }
  if (y_hi <= y_lo) y_hi = y_lo + 1;
  const double y_step = tick_step(y_lo, y_hi, 5);
  y_hi = std::ceil(y_hi / y_step - 1e-9) * y_step;
  y_lo = std::floor(y_lo / y_step + 1e-9) * y_step;
  const double x_step = tick_step(0, t_end / t_unit, 6);
  auto X = [&](double t) { return left + pw * (t / t_end); };
  auto Y = [&](double v) { return top + ph * (1 - (v - y_lo) / (y_hi - y_lo)); };
  std::ostringstream s;
  s.precision(6);
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"plot\" width=\"" << w << "\" height=\"" << h << "\" viewBox=\"0 0 " << w
    << ' ' << h << "\" role=\"img\" aria-label=\"" << html_escape(plot.title) << "\">\n";
  s << "<rect x=\"0\" y=\"0\" width=\"" << w << "\" height=\"" << h << "\" fill=\"white\"/>\n";
  s << "<text x=\"" << left << "\" y=\"20\" font-size=\"15\" font-weight=\"bold\">" << html_escape(plot.title) << "</text>\n";
  for (double v = y_lo; v <= y_hi + 1e-9 * y_step; v += y_step) {
    s << "<line x1=\"" << left << "\" x2=\"" << left + pw << "\" y1=\"" << Y(v) << "\" y2=\"" << Y(v)
      << "\" stroke=\"#e2e2e2\"/>\n";
    s << "<text x=\"" << left - 6 << "\" y=\"" << Y(v) + 4 << "\" font-size=\"12\" text-anchor=\"end\">" << fmt_number(v, y_step)
      << "</text>\n";
  }
  for (double t = 0; t <= t_end / t_unit + 1e-9 * x_step; t += x_step) {
    s << "<line x1=\"" << X(t * t_unit) << "\" x2=\"" << X(t * t_unit) << "\" y1=\"" << top + ph << "\" y2=\"" << top + ph + 5
      << "\" stroke=\"#444\"/>\n";
    s << "<text x=\"" << X(t * t_unit) << "\" y=\"" << top + ph + 19 << "\" font-size=\"12\" text-anchor=\"middle\">"
      << fmt_number(t, x_step) << "</text>\n";
  }
  s << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << pw << "\" height=\"" << ph
    << "\" fill=\"none\" stroke=\"#444\"/>\n";
  s << "<text x=\"" << left + pw / 2 << "\" y=\"" << h - 8 << "\" font-size=\"13\" text-anchor=\"middle\">time since the run start ["
    << (hours ? "h" : "min") << "]</text>\n";
  s << "<text x=\"16\" y=\"" << top + ph / 2 << "\" font-size=\"13\" text-anchor=\"middle\" transform=\"rotate(-90 16 " << top + ph / 2
    << ")\">" << html_escape(plot.unit) << "</text>\n";
  double ly = top + 10;
  for (const auto& l : plot.lines) {
    s << "<polyline fill=\"none\" stroke=\"" << l.colour << "\" stroke-width=\"2\" points=\"";
    for (std::size_t k = 0; k < l.values.size() && k < plot.time_s.size(); ++k)
      if (std::isfinite(l.values[k])) s << X(plot.time_s[k]) << ',' << Y(l.values[k]) << ' ';
    s << "\"/>\n";
    s << "<line x1=\"" << left + pw + 12 << "\" x2=\"" << left + pw + 34 << "\" y1=\"" << ly << "\" y2=\"" << ly << "\" stroke=\""
      << l.colour << "\" stroke-width=\"3\"/>\n";
    s << "<text x=\"" << left + pw + 40 << "\" y=\"" << ly + 4 << "\" font-size=\"12\">" << html_escape(l.name) << "</text>\n";
    ly += 20;
  }
  s << "</svg>\n";
  return s.str();
}

std::string render_html(const ReportPage& page) {
  std::ostringstream s;
  s << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" << html_escape(page.title)
    << "</title>\n<style>" << k_style << "</style>\n</head>\n<body>\n";
  s << "<h1>" << html_escape(page.title) << "</h1>\n";
  s << "<div class=\"verdict " << (page.verdict_ok ? "ok" : "bad") << "\">" << html_escape(page.verdict) << "</div>\n";
  s << "<table class=\"facts\">\n";
  for (const auto& [name, value] : page.facts)
    s << "<tr><td>" << html_escape(name) << "</td><td>" << html_escape(value) << "</td></tr>\n";
  s << "</table>\n";
  s << "<h2>Maps</h2>\n";
  for (const auto& p : page.pictures) {
    s << "<figure>\n<img alt=\"" << html_escape(p.title) << "\" src=\"data:image/png;base64," << base64(p.png) << "\">\n";
    s << "<figcaption>" << html_escape(p.caption) << " Picture: <a href=\"" << html_escape(p.png_file) << "\">" << html_escape(p.png_file)
      << "</a>; data: <a href=\"" << html_escape(p.product_file) << "\">" << html_escape(p.product_file) << "</a>.</figcaption>\n</figure>\n";
  }
  s << "<h2>Over time</h2>\n";
  for (const auto& p : page.plots) s << "<div>\n" << plot_svg(p) << "</div>\n";
  s << "<h2>Products</h2>\n<ul>\n";
  for (const auto& l : page.products)
    s << "<li><a href=\"" << html_escape(l.file) << "\">" << html_escape(l.file) << "</a>: " << html_escape(l.what) << "</li>\n";
  s << "</ul>\n";
  s << "<h2>Scenario as run</h2>\n<pre>" << html_escape(page.scenario_toml) << "</pre>\n";
  s << "<script>" << k_script << "</script>\n</body>\n</html>\n";
  return s.str();
}

}  // namespace rainflood::report
