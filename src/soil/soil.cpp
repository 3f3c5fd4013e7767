#include "soil/soil.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/error.hpp"

namespace rainflood::soil {

using physics::VolumeCount;

LossModel loss_model_of(const std::string& name, const std::string& key) {
  if (name == "none") return LossModel::None;
  if (name == "constant") return LossModel::Constant;
  if (name == "green_ampt") return LossModel::GreenAmpt;
  throw ConfigError(key + " = '" + name + "': expected none, constant or green_ampt");
}

std::string name_of(LossModel m) {
  switch (m) {
    case LossModel::Constant: return "constant";
    case LossModel::GreenAmpt: return "green_ampt";
    default: return "none";
  }
}

SoilSettings settings_of(const scenario::Scenario& sc) {
  SoilSettings s;
  s.model = loss_model_of(sc.infiltration_model, "infiltration.model");
  s.landcover_raster = sc.landcover_raster;
  s.landcover_table = sc.landcover_table;
  const double mm = 1e-3, mm_h = 1e-3 / 3600.0;
  if (s.model == LossModel::Constant) {
    s.parameters = {{"initial_loss_mm", "infiltration.initial_loss_raster", sc.initial_loss_mm, sc.initial_loss_raster, mm, 1e4,
                     &SoilParameters::initial_loss_m},
                    {"rate_mm_h", "infiltration.rate_raster", sc.loss_rate_mm_h, sc.loss_rate_raster, mm_h, 1e4, &SoilParameters::rate_m_s}};
  } else if (s.model == LossModel::GreenAmpt) {
    s.parameters = {{"ks_mm_h", "infiltration.ks_raster", sc.ks_mm_h, sc.ks_raster, mm_h, 1e4, &SoilParameters::ks_m_s},
                    {"psi_mm", "infiltration.psi_raster", sc.psi_mm, sc.psi_raster, mm, 1e5, &SoilParameters::psi_m},
                    {"dtheta", "infiltration.dtheta_raster", sc.dtheta, sc.dtheta_raster, 1.0, 1.0, &SoilParameters::dtheta}};
  }
  // A raster or table for a model that does not use it would be ignored without a word: refuse it.
  const std::vector<std::pair<std::string, std::string>> rasters = {
      {"infiltration.initial_loss_raster", sc.initial_loss_raster}, {"infiltration.rate_raster", sc.loss_rate_raster},
      {"infiltration.ks_raster", sc.ks_raster},                     {"infiltration.psi_raster", sc.psi_raster},
      {"infiltration.dtheta_raster", sc.dtheta_raster},             {"infiltration.landcover_raster", sc.landcover_raster}};
  for (const auto& [key, path] : rasters) {
    if (path.empty() || key == "infiltration.landcover_raster") continue;
    bool used = false;
    for (const auto& p : s.parameters) used = used || p.raster_key == key;
    if (!used)
      throw ConfigError("scenario: " + key + " = '" + path + "' is set, but infiltration.model = " + sc.infiltration_model +
                        " does not use it; expected the model it belongs to");
  }
  if (s.model == LossModel::None && !sc.landcover_raster.empty())
    throw ConfigError("scenario: infiltration.landcover_raster = '" + sc.landcover_raster +
                      "' is set, but infiltration.model = none; expected constant or green_ampt");
  return s;
}

SoilParameters uniform_parameters(const SoilSettings& s, int nx, int ny) {
  SoilParameters p;
  p.model = s.model;
  for (const auto& src : s.parameters) p.*(src.grid) = core::Grid<float>(nx, ny, static_cast<float>(src.uniform * src.to_si));
  return p;
}

double green_ampt_after(double F, double ks_m_s, double P_m, double dt_s) {
  const double K = ks_m_s * dt_s;  // [m] the conductivity's share of the step
  if (K <= 0) return F;
  if (P_m <= 0) return F + K;
  const double q = F + P_m;
  // h(a) = a - P ln(1 + a / q) - K on a = F2 - F >= 0: h(0) = -K < 0, h convex and rising.
  auto h = [&](double a) { return a - P_m * std::log1p(a / q) - K; };
  double a = K + std::sqrt(2.0 * P_m * K);
  while (h(a) < 0) a *= 2.0;
  // Newton from the right of the root stays to its right and falls monotonically onto it.
  for (int it = 0; it < 100; ++it) {
    const double slope = (F + a) / (q + a);
    const double step = h(a) / slope;
    if (!(step > 0)) break;
    a -= step;
    if (step <= 1e-15 * a) break;
  }
  return F + std::max(a, 0.0);
}

Soil::Soil(SoilParameters params, const core::Grid<std::uint8_t>& valid, double cell_area_m2)
    : m_params(std::move(params)), m_valid(valid), m_cell_area(cell_area_m2) {
  m_state.infiltrated.assign(valid.size(), 0);
  m_state.credit.assign(valid.size(), 0);
}

core::Grid<VolumeCount> Soil::capacity(double dt_s) const {
  core::Grid<VolumeCount> out(m_valid.nx, m_valid.ny, 0);
  if (!active() || dt_s <= 0) return out;
  const double to_m = physics::k_volume_unit_m3 / m_cell_area;  // counts -> m over the cell
  const auto cells = static_cast<std::int64_t>(out.size());
  const double cap = 1e18;  // counts; far above any cell's water
#pragma omp parallel for schedule(static)
  for (std::int64_t c = 0; c < cells; ++c) {
    if (!m_valid.data[c]) continue;
    const double F = static_cast<double>(m_state.infiltrated[c]) * to_m;
    double potential = 0;  // [m] over the step
    if (m_params.model == LossModel::Constant) {
      potential = std::max(0.0, m_params.initial_loss_m.data[c] - F) + m_params.rate_m_s.data[c] * dt_s;
    } else {
      const double P = static_cast<double>(m_params.psi_m.data[c]) * m_params.dtheta.data[c];
      potential = green_ampt_after(F, m_params.ks_m_s.data[c], P, dt_s) - F;
    }
    out.data[c] = static_cast<VolumeCount>(std::min(cap, std::floor(std::max(0.0, potential) / to_m)));
  }
  return out;
}

void Soil::book(const core::Grid<VolumeCount>& taken) {
  for (std::size_t c = 0; c < taken.size(); ++c) {
    m_state.infiltrated[c] += taken.data[c];
    m_total += taken.data[c];
  }
}

core::Grid<float> Soil::infiltrated_depth_m() const {
  core::Grid<float> out(m_valid.nx, m_valid.ny, 0.0f);
  for (std::size_t c = 0; c < out.size(); ++c)
    out.data[c] = m_valid.data[c] ? static_cast<float>(physics::to_m3(m_state.infiltrated[c]) / m_cell_area)
                                  : std::numeric_limits<float>::quiet_NaN();
  return out;
}

void Soil::restore_state(const SoilState& s) {
  if (s.infiltrated.size() != m_valid.size() || s.credit.size() != m_valid.size())
    throw ConfigError("--resume: the checkpoint's soil has " + std::to_string(s.infiltrated.size()) + " cells; expected " +
                      std::to_string(m_valid.size()));
  m_state = s;
  m_total = 0;
  for (auto v : m_state.infiltrated) m_total += v;
}

std::string Soil::describe() const {
  if (!active()) return "infiltration none";
  auto range = [&](const core::Grid<float>& g, double scale, const char* unit) {
    double lo = INFINITY, hi = -INFINITY;
    for (std::size_t c = 0; c < g.size(); ++c)
      if (m_valid.data[c]) {
        lo = std::min(lo, static_cast<double>(g.data[c]));
        hi = std::max(hi, static_cast<double>(g.data[c]));
      }
    std::ostringstream s;
    s << lo * scale;
    if (hi > lo) s << ".." << hi * scale;
    s << " " << unit;
    return s.str();
  };
  if (m_params.model == LossModel::Constant)
    return "infiltration constant: initial loss " + range(m_params.initial_loss_m, 1000, "mm") + ", then " +
           range(m_params.rate_m_s, 3.6e6, "mm/h");
  return "infiltration green_ampt: Ks " + range(m_params.ks_m_s, 3.6e6, "mm/h") + ", psi " + range(m_params.psi_m, 1000, "mm") +
         ", dtheta " + range(m_params.dtheta, 1, "");
}

bool LandCoverTable::has_column(const std::string& column) const {
  return std::find(columns.begin(), columns.end(), column) != columns.end();
}

double LandCoverTable::value(std::int64_t code, const std::string& column, const std::string& file) const {
  const auto col = std::find(columns.begin(), columns.end(), column);
  if (col == columns.end())
    throw InputError("infiltration.landcover_table: '" + file + "' has no column '" + column + "'; expected one for the model's parameters");
  const auto row = std::find(classes.begin(), classes.end(), code);
  if (row == classes.end())
    throw InputError("infiltration.landcover_table: '" + file + "' has no row for class " + std::to_string(code) +
                     ", which the land-cover raster holds; expected a row for every class in the raster");
  return values[static_cast<std::size_t>(row - classes.begin())][static_cast<std::size_t>(col - columns.begin())];
}

namespace {
std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) {
    const auto a = field.find_first_not_of(" \t");
    const auto b = field.find_last_not_of(" \t");
    out.push_back(a == std::string::npos ? "" : field.substr(a, b - a + 1));
  }
  return out;
}
}  // namespace

LandCoverTable read_land_cover_table(const std::string& path, const std::string& key) {
  std::ifstream in(path);
  if (!in) throw InputError(key + ": '" + path + "': cannot open the file");
  LandCoverTable t;
  std::string line;
  int line_no = 0;
  const std::string where = key + ": '" + path + "' line ";
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos || line[0] == '#') continue;
    const std::vector<std::string> f = split_fields(line);
    if (t.columns.empty() && t.classes.empty()) {
      if (f.size() < 2 || f[0] != "class")
        throw InputError(where + std::to_string(line_no) + ": '" + line + "'; expected a header 'class,<parameter>,...'");
      t.columns.assign(f.begin() + 1, f.end());
      continue;
    }
    if (f.size() != t.columns.size() + 1)
      throw InputError(where + std::to_string(line_no) + ": " + std::to_string(f.size()) + " fields; expected " +
                       std::to_string(t.columns.size() + 1) + " as in the header");
    std::vector<double> row;
    std::int64_t code = 0;
    try {
      std::size_t used = 0;
      code = std::stoll(f[0], &used);
      if (used != f[0].size()) throw std::invalid_argument(f[0]);
      for (std::size_t k = 1; k < f.size(); ++k) {
        const double v = std::stod(f[k], &used);
        if (used != f[k].size()) throw std::invalid_argument(f[k]);
        if (!std::isfinite(v) || v < 0)
          throw InputError(where + std::to_string(line_no) + ": class " + f[0] + " " + t.columns[k - 1] + " = " + f[k] +
                           "; expected a finite value >= 0");
        row.push_back(v);
      }
    } catch (const InputError&) {
      throw;
    } catch (const std::exception&) {
      throw InputError(where + std::to_string(line_no) + ": '" + line + "'; expected an integer class and numbers");
    }
    if (std::find(t.classes.begin(), t.classes.end(), code) != t.classes.end())
      throw InputError(where + std::to_string(line_no) + ": class " + f[0] + " appears twice; expected one row per class");
    t.classes.push_back(code);
    t.values.push_back(std::move(row));
  }
  if (t.classes.empty()) throw InputError(key + ": '" + path + "': no class rows; expected a header and one row per class");
  return t;
}

}  // namespace rainflood::soil
