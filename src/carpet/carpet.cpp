#include "carpet/carpet.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/error.hpp"
#include "physics/ordered_float.hpp"
#include "physics/sph_particle.hpp"

namespace rainflood::carpet {
namespace {

constexpr float k_dry = -std::numeric_limits<float>::infinity();

}  // namespace

Carpet::Carpet(const terrain::Terrain& terrain, const CarpetConfig& config, double particle_spacing)
    : m_t(terrain), m_config(config), m_spacing(particle_spacing), m_k(config.cells_per_dem_cell) {
  if (m_k < 1 || m_k > 16)
    throw ConfigError("carpet.cells_per_dem_cell = " + std::to_string(m_k) + ": expected 1..16");
  m_nx = terrain.nx() * m_k;
  m_ny = terrain.ny() * m_k;
  m_cdx = terrain.dx / m_k;
  m_cdy = terrain.dy / m_k;
  m_side = 1;
  m_levels = 1;
  while (m_side < std::max(m_nx, m_ny)) {
    m_side *= 2;
    ++m_levels;
  }
  m_terrain.resize(static_cast<std::size_t>(m_levels));
  m_height.resize(static_cast<std::size_t>(m_levels));
  for (int l = 0, side = m_side; l < m_levels; ++l, side /= 2) {
    m_terrain[static_cast<std::size_t>(l)].assign(static_cast<std::size_t>(side) * side, std::numeric_limits<float>::infinity());
    m_height[static_cast<std::size_t>(l)].assign(static_cast<std::size_t>(side) * side, k_dry);
  }
  // Leaf terrain: the bilinear bed at the carpet cell centre (absolute); padding and nodata stay +inf.
  const double datum = sph::terrain_datum(terrain);
  const core::Grid<float> bed = sph::bed_elevations(terrain, datum);
  const physics::BedView b{bed.data.data(), terrain.valid.data.data(), nullptr, bed.nx, bed.ny,
                           static_cast<float>(terrain.dx), static_cast<float>(terrain.dy)};
  auto& leaf_terrain = m_terrain[0];
  auto& leaf_height = m_height[0];
#pragma omp parallel for schedule(static)
  for (int iy = 0; iy < m_ny; ++iy)
    for (int ix = 0; ix < m_nx; ++ix) {
      if (!terrain.valid.at(ix / m_k, iy / m_k)) continue;
      float gx = 0, gy = 0;
      const float z = physics::bed_height(b, static_cast<float>((ix + 0.5) * m_cdx), static_cast<float>((iy + 0.5) * m_cdy), gx, gy);
      leaf_terrain[leaf(ix, iy)] = static_cast<float>(z + datum);
      leaf_height[leaf(ix, iy)] = leaf_terrain[leaf(ix, iy)];  // dry: the carpet lies on the terrain
    }
  m_velocity.assign(leaf_height.size(), 0.0f);
  m_top_bits.assign(leaf_height.size(), 0);
  propagate();
}

void Carpet::update(const sph::ParticleBatch& p, double datum, double dt) {
  // 1. Bin: the highest particle top (centre + s/2) per leaf.
  const std::uint32_t empty = physics::ordered_bits(k_dry);
  std::fill(m_top_bits.begin(), m_top_bits.end(), empty);
  const auto n = static_cast<std::int64_t>(p.size());
  const auto half = static_cast<float>(0.5 * m_spacing);
  const auto fdatum = static_cast<float>(datum);
  const double r = m_config.footprint_per_s * m_spacing;
  const double r2 = r * r;
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    const std::uint32_t mine = physics::ordered_bits(p.z[i] + fdatum + half);
    const int x0 = std::max(0, static_cast<int>(std::floor((p.x[i] - r) / m_cdx)));
    const int x1 = std::min(m_nx - 1, static_cast<int>(std::floor((p.x[i] + r) / m_cdx)));
    const int y0 = std::max(0, static_cast<int>(std::floor((p.y[i] - r) / m_cdy)));
    const int y1 = std::min(m_ny - 1, static_cast<int>(std::floor((p.y[i] + r) / m_cdy)));
    for (int iy = y0; iy <= y1; ++iy)
      for (int ix = x0; ix <= x1; ++ix) {
        const double dx = (ix + 0.5) * m_cdx - p.x[i];
        const double dy = (iy + 0.5) * m_cdy - p.y[i];
        // The particle's own cell always counts, however small its footprint.
        if (dx * dx + dy * dy > r2 && (ix != static_cast<int>(p.x[i] / m_cdx) || iy != static_cast<int>(p.y[i] / m_cdy)))
          continue;
        physics::atomic_max_ordered(m_top_bits[leaf(ix, iy)], mine);
      }
  }
  // 2. Leaves: pushed up to the water top at once; where water has gone, fall under gravity.
  auto& h = m_height[0];
  const auto& ground = m_terrain[0];
  const auto g = static_cast<float>(m_config.gravity_m_s2);
  const auto fdt = static_cast<float>(dt);
#pragma omp parallel for schedule(static)
  for (int iy = 0; iy < m_ny; ++iy)
    for (int ix = 0; ix < m_nx; ++ix) {
      const std::size_t c = leaf(ix, iy);
      if (!std::isfinite(ground[c])) continue;
      const float floor_here = std::max(ground[c], physics::from_ordered_bits(m_top_bits[c]));
      if (floor_here >= h[c]) {
        h[c] = floor_here;
        m_velocity[c] = 0.0f;
      } else {
        m_velocity[c] += g * fdt;
        h[c] = std::max(floor_here, h[c] - m_velocity[c] * fdt);
        if (h[c] == floor_here) m_velocity[c] = 0.0f;
      }
    }
  propagate();
}

void Carpet::propagate() {
  // Bottom-up: a node holds the lowest terrain and the highest carpet of its four children.
  for (int l = 1, side = m_side / 2; l < m_levels; ++l, side /= 2) {
    const auto& ct = m_terrain[static_cast<std::size_t>(l - 1)];
    const auto& ch = m_height[static_cast<std::size_t>(l - 1)];
    auto& t = m_terrain[static_cast<std::size_t>(l)];
    auto& hh = m_height[static_cast<std::size_t>(l)];
    const int child_side = side * 2;
#pragma omp parallel for schedule(static) if (side >= 64)
    for (int y = 0; y < side; ++y)
      for (int x = 0; x < side; ++x) {
        const std::size_t a = static_cast<std::size_t>(2 * y) * child_side + 2 * x;
        const std::size_t b = a + static_cast<std::size_t>(child_side);
        t[static_cast<std::size_t>(y) * side + x] = std::min({ct[a], ct[a + 1], ct[b], ct[b + 1]});
        hh[static_cast<std::size_t>(y) * side + x] = std::max({ch[a], ch[a + 1], ch[b], ch[b + 1]});
      }
  }
}

std::vector<WetCell> Carpet::wet_cells() const {
  std::vector<WetCell> out;
  m_visits = 0;
  const auto eps = static_cast<float>(m_config.wet_threshold_m);
  // Depth-first; a subtree whose highest carpet is not above its lowest terrain holds no water.
  struct Node {
    int level, x, y;
  };
  std::vector<Node> stack{{m_levels - 1, 0, 0}};
  while (!stack.empty()) {
    const Node nd = stack.back();
    stack.pop_back();
    ++m_visits;
    const int side = m_side >> nd.level;
    const std::size_t c = static_cast<std::size_t>(nd.y) * side + nd.x;
    const float top = m_height[static_cast<std::size_t>(nd.level)][c];
    const float low = m_terrain[static_cast<std::size_t>(nd.level)][c];
    if (!(top > low + eps)) continue;  // dry below (or all padding)
    if (nd.level == 0) {
      if (nd.x < m_nx && nd.y < m_ny) out.push_back({nd.x, nd.y, top, top - low});
      continue;
    }
    for (int q = 3; q >= 0; --q) stack.push_back({nd.level - 1, 2 * nd.x + (q & 1), 2 * nd.y + (q >> 1)});
  }
  return out;
}

core::Grid<float> Carpet::depth_on_dem() const {
  core::Grid<float> d(m_t.nx(), m_t.ny(), 0.0f);
  const float inv = 1.0f / static_cast<float>(m_k * m_k);
  const auto& h = m_height[0];
  const auto& ground = m_terrain[0];
#pragma omp parallel for schedule(static)
  for (int cy = 0; cy < m_t.ny(); ++cy)
    for (int cx = 0; cx < m_t.nx(); ++cx) {
      if (!m_t.valid.at(cx, cy)) {
        d.at(cx, cy) = std::nanf("");
        continue;
      }
      float sum = 0;
      for (int j = 0; j < m_k; ++j)
        for (int i = 0; i < m_k; ++i) {
          const std::size_t c = leaf(cx * m_k + i, cy * m_k + j);
          sum += std::max(0.0f, h[c] - ground[c]);
        }
      d.at(cx, cy) = sum * inv;
    }
  return d;
}

core::Grid<float> Carpet::surface_on_dem() const {
  core::Grid<float> s(m_t.nx(), m_t.ny(), std::nanf(""));
  const auto& h = m_height[0];
#pragma omp parallel for schedule(static)
  for (int cy = 0; cy < m_t.ny(); ++cy)
    for (int cx = 0; cx < m_t.nx(); ++cx) {
      if (!m_t.valid.at(cx, cy)) continue;
      float top = m_t.elevation.at(cx, cy);
      for (int j = 0; j < m_k; ++j)
        for (int i = 0; i < m_k; ++i) top = std::max(top, h[leaf(cx * m_k + i, cy * m_k + j)]);
      s.at(cx, cy) = top;
    }
  return s;
}

std::vector<float> Carpet::save_state() const {
  std::vector<float> s(m_height[0]);
  s.insert(s.end(), m_velocity.begin(), m_velocity.end());
  return s;
}

void Carpet::restore_state(const std::vector<float>& s) {
  const std::size_t n = m_height[0].size();
  if (s.size() != 2 * n) throw Error("carpet: checkpoint does not match this carpet's size");
  std::copy(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(n), m_height[0].begin());
  std::copy(s.begin() + static_cast<std::ptrdiff_t>(n), s.end(), m_velocity.begin());
  propagate();
}

}  // namespace rainflood::carpet
