#include "products/flood_products.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace rainflood::products {

core::Grid<float> cell_speed(const terrain::Terrain& t, const sph::ParticleBatch& p) {
  core::Grid<double> sum(t.nx(), t.ny(), 0.0);
  core::Grid<int> count(t.nx(), t.ny(), 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::size_t c = terrain::cell_of(t, p.x[i], p.y[i]);
    sum.data[c] += std::hypot(p.vx[i], p.vy[i]);
    ++count.data[c];
  }
  core::Grid<float> out(t.nx(), t.ny(), 0.0f);
  for (std::size_t c = 0; c < out.size(); ++c) {
    if (!t.valid.data[c]) out.data[c] = std::nanf("");
    else if (count.data[c]) out.data[c] = static_cast<float>(sum.data[c] / count.data[c]);
  }
  return out;
}

WaterState water_state(const terrain::Terrain& t, const core::Grid<float>& depth, const core::Grid<float>& speed,
                       double wet_threshold_m) {
  WaterState s{depth, core::Grid<float>(t.nx(), t.ny(), std::nanf("")), speed};
  for (std::size_t c = 0; c < depth.size(); ++c) {
    if (!t.valid.data[c]) {
      s.depth.data[c] = s.speed.data[c] = std::nanf("");
      continue;
    }
    if (depth.data[c] > wet_threshold_m) s.wse.data[c] = t.elevation.data[c] + depth.data[c];
    else s.speed.data[c] = 0.0f;
  }
  return s;
}

double volume_under(const terrain::Terrain& t, const core::Grid<float>& depth) {
  double v = 0;
  for (std::size_t c = 0; c < depth.size(); ++c)
    if (t.valid.data[c] && std::isfinite(depth.data[c])) v += depth.data[c];
  return v * t.dx * t.dy;
}

double wet_area(const terrain::Terrain& t, const core::Grid<float>& depth, double threshold_m) {
  std::size_t wet = 0;
  for (std::size_t c = 0; c < depth.size(); ++c)
    if (t.valid.data[c] && depth.data[c] > threshold_m) ++wet;
  return static_cast<double>(wet) * t.dx * t.dy;
}

double largest_depth(const terrain::Terrain& t, const core::Grid<float>& depth) {
  double top = 0;
  for (std::size_t c = 0; c < depth.size(); ++c)
    if (t.valid.data[c]) top = std::max(top, static_cast<double>(depth.data[c]));
  return top;
}

FloodMaps::FloodMaps(const terrain::Terrain& t, double arrival_threshold_m) : m_t(t), m_threshold(arrival_threshold_m) {
  const float nan = std::nanf("");
  for (auto* g : {&max_depth, &max_speed, &time_of_max_depth, &duration, &hazard, &final_depth})
    *g = core::Grid<float>(t.nx(), t.ny(), 0.0f);
  arrival_time = core::Grid<float>(t.nx(), t.ny(), nan);  // never reached: NaN (nodata in the file)
  for (std::size_t c = 0; c < max_depth.size(); ++c)
    if (!t.valid.data[c])
      for (auto* g : {&max_depth, &max_speed, &time_of_max_depth, &duration, &hazard, &final_depth}) g->data[c] = nan;
}

void FloodMaps::sample(const WaterState& s, double t, double dt) {
  const auto ft = static_cast<float>(t);
  const auto fdt = static_cast<float>(dt);
  const auto thr = static_cast<float>(m_threshold);
#pragma omp parallel for schedule(static)
  for (std::size_t c = 0; c < s.depth.size(); ++c) {
    if (!m_t.valid.data[c]) continue;
    const float d = s.depth.data[c];
    const float v = s.speed.data[c];
    if (d > max_depth.data[c]) {
      max_depth.data[c] = d;
      time_of_max_depth.data[c] = ft;
    }
    max_speed.data[c] = std::max(max_speed.data[c], v);
    hazard.data[c] = std::max(hazard.data[c], d * (v + 0.5f));
    if (d > thr) {
      if (std::isnan(arrival_time.data[c])) arrival_time.data[c] = ft;
      duration.data[c] += fdt;
    }
    final_depth.data[c] = d;
  }
}

std::vector<float> FloodMaps::save_state() const {
  std::vector<float> s;
  for (const auto* g : {&max_depth, &max_speed, &time_of_max_depth, &arrival_time, &duration, &hazard, &final_depth})
    s.insert(s.end(), g->data.begin(), g->data.end());
  return s;
}

void FloodMaps::restore_state(const std::vector<float>& s) {
  const std::size_t n = max_depth.size();
  if (s.size() != 7 * n) throw Error("products: checkpoint does not match this grid");
  std::size_t k = 0;
  for (auto* g : {&max_depth, &max_speed, &time_of_max_depth, &arrival_time, &duration, &hazard, &final_depth}) {
    std::copy(s.begin() + static_cast<std::ptrdiff_t>(k * n), s.begin() + static_cast<std::ptrdiff_t>((k + 1) * n), g->data.begin());
    ++k;
  }
}

}  // namespace rainflood::products
