#include "shallow/surface_map.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <queue>
#include <utility>

namespace rainflood::shallow {

namespace {
constexpr std::int32_t k_untouched = -1;
constexpr std::int32_t k_touched = -2;  ///< under a kernel, not yet given a component
}  // namespace

SurfaceMap::SurfaceMap(int nx, int ny) : m_nx(nx), m_ny(ny) {
  const auto cells = static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny);
  m_sum_w.assign(cells, 0.0);
  m_sum_eta.assign(cells, 0.0);
  m_sum_u.assign(cells, 0.0);
  m_fed.assign(cells, 0);
  m_label.assign(cells, k_untouched);
}

void SurfaceMap::draw(const physics::ShallowParticlesView& p, const physics::ShallowTerrainView& t, const float* eta, float splat_h_min,
                      float cell_area, core::Grid<float>& depth, core::Grid<float>& speed) {
  for (std::int64_t c : m_wet) depth.data[c] = 0.0f, speed.data[c] = 0.0f;
  m_wet.clear();
  m_touched.clear();
  auto touch = [&](std::int64_t c) {
    if (m_label[c] != k_untouched) return;
    m_label[c] = k_touched;
    m_touched.push_back(c);
  };
  // 1. Each particle's kernel over the valid cells whose bed lies below its surface (and its own cell):
  //    the kernel-summed depth, the volume-weighted surface and speed.
  for (std::int64_t i = 0; i < p.n; ++i) {
    const float xi = p.x[i], yi = p.y[i], ei = eta[i];
    const float h = physics::max_f(p.h[i], splat_h_min);
    const double vol = p.volume_m3(i);
    const double s = std::sqrt(static_cast<double>(p.u[i]) * p.u[i] + static_cast<double>(p.v[i]) * p.v[i]);
    const std::int64_t own = t.cell_of(xi, yi);
    if (t.valid[own]) {
      touch(own);
      m_fed[own] = 1;
    }
    const float inv_h2 = 1.0f / (h * h);
    t.for_cells_near(xi, yi, 2.0f * h, [&](int ix, int iy, float xc, float yc) {
      if (!t.inside(ix, iy)) return;
      const std::int64_t c = static_cast<std::int64_t>(iy) * t.nx + ix;
      if (!t.valid[c] || (!(t.bed[c] < ei) && c != own)) return;
      const float w = physics::wendland2d_inv((xc - xi) * (xc - xi) + (yc - yi) * (yc - yi), inv_h2);
      if (!(w > 0.0f)) return;
      touch(c);
      const double vw = vol * static_cast<double>(w);
      m_sum_w[c] += vw;
      m_sum_eta[c] += vw * ei;
      m_sum_u[c] += vw * s;
    });
  }
  // 2. The surface less the bed, at most k_depth_cap times the kernel-summed depth; a particle's own cell
  //    is wet whatever the surface says there. m_sum_eta now holds this shape [m].
  for (std::int64_t c : m_touched) {
    const double a = m_sum_w[c];
    double shape = 0;
    if (a > 0) shape = std::min(m_sum_eta[c] / a - static_cast<double>(t.bed[c]), k_depth_cap * a);
    if (m_fed[c] && !(shape > 0)) shape = a > 0 ? a : 1e-6;
    m_sum_eta[c] = shape > 0 ? shape : 0.0;
  }
  // 3. The wet components (4-connected cells of positive shape) that hold a particle's centre: water
  //    reaches a cell only through cells the surface lies above. Each component's shape is scaled to the
  //    volume of the particles whose centres lie in it.
  std::vector<double> shape_sum, volume_sum;
  for (std::int64_t seed : m_touched) {
    if (!m_fed[seed] || m_label[seed] != k_touched || !(m_sum_eta[seed] > 0)) continue;
    const auto k = static_cast<std::int32_t>(shape_sum.size());
    double sum = 0;
    m_queue.clear();
    m_queue.push_back(seed);
    m_label[seed] = k;
    for (std::size_t q = 0; q < m_queue.size(); ++q) {
      const std::int64_t c = m_queue[q];
      sum += m_sum_eta[c];
      const int ix = static_cast<int>(c % m_nx), iy = static_cast<int>(c / m_nx);
      const int nbx[4] = {ix - 1, ix + 1, ix, ix}, nby[4] = {iy, iy, iy - 1, iy + 1};
      for (int e = 0; e < 4; ++e) {
        if (nbx[e] < 0 || nby[e] < 0 || nbx[e] >= m_nx || nby[e] >= m_ny) continue;
        const std::int64_t o = static_cast<std::int64_t>(nby[e]) * m_nx + nbx[e];
        if (m_label[o] != k_touched || !(m_sum_eta[o] > 0)) continue;
        m_label[o] = k;
        m_queue.push_back(o);
      }
    }
    shape_sum.push_back(sum * cell_area);
    volume_sum.push_back(0.0);
  }
  for (std::int64_t i = 0; i < p.n; ++i) {
    const std::int64_t own = t.cell_of(p.x[i], p.y[i]);
    if (m_label[own] >= 0) volume_sum[static_cast<std::size_t>(m_label[own])] += p.volume_m3(i);
  }
  for (std::int64_t c : m_touched) {
    const std::int32_t k = m_label[c];
    if (k >= 0 && shape_sum[static_cast<std::size_t>(k)] > 0) {
      depth.data[c] = static_cast<float>(m_sum_eta[c] * volume_sum[static_cast<std::size_t>(k)] / shape_sum[static_cast<std::size_t>(k)]);
      speed.data[c] = m_sum_w[c] > 0 ? static_cast<float>(m_sum_u[c] / m_sum_w[c]) : 0.0f;
      m_wet.push_back(c);
    }
    m_sum_w[c] = m_sum_eta[c] = m_sum_u[c] = 0.0;
    m_label[c] = k_untouched;
    m_fed[c] = 0;
  }
}

void graded_minimum(int nx, int ny, float dx, float dy, const std::vector<std::int64_t>& members,
                    const std::function<bool(int, int)>& is_member, float slope, float floor, std::vector<float>& value) {
  const float diag = std::hypot(dx, dy);
  const int ox[8] = {-1, 1, 0, 0, -1, 1, -1, 1}, oy[8] = {0, 0, -1, 1, -1, -1, 1, 1};
  const float step[8] = {slope * dx, slope * dx, slope * dy, slope * dy, slope * diag, slope * diag, slope * diag, slope * diag};
  auto member = [&](int ix, int iy) { return ix >= 0 && iy >= 0 && ix < nx && iy < ny && is_member(ix, iy); };
  // Dijkstra from every member, smallest value first.
  using Item = std::pair<float, std::int64_t>;
  std::vector<Item> start;
  start.reserve(members.size());
  for (std::int64_t c : members) {
    const int ix = static_cast<int>(c % nx), iy = static_cast<int>(c / nx);
    float v = value[static_cast<std::size_t>(c)];
    for (int e = 0; e < 8; ++e)
      if (!member(ix + ox[e], iy + oy[e])) v = std::min(v, floor + step[e]);
    value[static_cast<std::size_t>(c)] = v;
    start.emplace_back(v, c);
  }
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> front(std::greater<Item>{}, std::move(start));
  while (!front.empty()) {
    const auto [v, c] = front.top();
    front.pop();
    if (v > value[static_cast<std::size_t>(c)]) continue;
    const int ix = static_cast<int>(c % nx), iy = static_cast<int>(c / nx);
    for (int e = 0; e < 8; ++e) {
      const int jx = ix + ox[e], jy = iy + oy[e];
      if (!member(jx, jy)) continue;
      const std::int64_t o = static_cast<std::int64_t>(jy) * nx + jx;
      const float nv = v + step[e];
      if (nv < value[static_cast<std::size_t>(o)]) {
        value[static_cast<std::size_t>(o)] = nv;
        front.emplace(nv, o);
      }
    }
  }
}

}  // namespace rainflood::shallow
