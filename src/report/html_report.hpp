#pragma once
// report.html (issue 20): one self-contained page per run, needing no network to open. The quicklooks
// are embedded as base64 PNGs; the plots over time are inline SVG, whose text the browser sets in its
// own fonts.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace rainflood::report {

struct Picture {
  std::string title;
  std::string caption;
  std::string png_file;      ///< the quicklook beside the report (relative link)
  std::string product_file;  ///< the GeoTIFF it shows (relative link)
  std::vector<std::uint8_t> png;
};

struct Line {
  std::string name;
  std::vector<double> values;  ///< one per time of the plot
  std::string colour;          ///< CSS colour
};

struct Plot {
  std::string title;
  std::string unit;            ///< of the y axis
  std::vector<double> time_s;  ///< x axis [s]
  std::vector<Line> lines;
};

struct ProductLink {
  std::string file;  ///< relative to the report
  std::string what;
};

struct ReportPage {
  std::string title;
  std::string verdict;       ///< one line: the mass balance and whether the run finished
  bool verdict_ok = true;
  std::vector<std::pair<std::string, std::string>> facts;  ///< (name, value), in order
  std::vector<Picture> pictures;
  std::vector<Plot> plots;
  std::string scenario_toml;
  std::vector<ProductLink> products;
};

/// The page as HTML5.
std::string render_html(const ReportPage& page);

/// RFC 4648 base64 of `bytes`.
std::string base64(const std::vector<std::uint8_t>& bytes);

/// `text` with &, <, >, " and ' escaped for HTML text and attributes.
std::string html_escape(const std::string& text);

/// The plot as an inline SVG element (axes with ticks in the plot's unit, time in minutes or hours).
std::string plot_svg(const Plot& plot);

}  // namespace rainflood::report
