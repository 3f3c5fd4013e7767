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
  m_grid.nx = terrain.nx() * m_k;
  m_grid.ny = terrain.ny() * m_k;
  m_grid.cdx = terrain.dx / m_k;
  m_grid.cdy = terrain.dy / m_k;
  m_grid.radius = config.footprint_per_s * particle_spacing;
  m_grid.side = 1;
  m_levels = 1;
  while (m_grid.side < std::max(m_grid.nx, m_grid.ny)) {
    m_grid.side *= 2;
    ++m_levels;
  }
  m_terrain.resize(static_cast<std::size_t>(m_levels));
  for (int l = 0, side = m_grid.side; l < m_levels; ++l, side /= 2)
    m_terrain[static_cast<std::size_t>(l)].assign(static_cast<std::size_t>(side) * side, std::numeric_limits<float>::infinity());
  // Leaf terrain: the bilinear bed at the carpet cell centre (absolute); padding and nodata stay +inf.
  const double datum = sph::terrain_datum(terrain);
  const core::Grid<float> bed = sph::bed_elevations(terrain, datum);
  const physics::BedView b{bed.data.data(), terrain.valid.data.data(), nullptr, bed.nx, bed.ny,
                           static_cast<float>(terrain.dx), static_cast<float>(terrain.dy)};
  auto& leaf_terrain = m_terrain[0];
#pragma omp parallel for schedule(static)
  for (int iy = 0; iy < m_grid.ny; ++iy)
    for (int ix = 0; ix < m_grid.nx; ++ix) {
      if (!terrain.valid.at(ix / m_k, iy / m_k)) continue;
      float gx = 0, gy = 0;
      const float z = physics::bed_height(b, static_cast<float>((ix + 0.5) * m_grid.cdx), static_cast<float>((iy + 0.5) * m_grid.cdy), gx, gy);
      leaf_terrain[leaf(ix, iy)] = static_cast<float>(z + datum);
    }
  // Bottom-up: a node holds the lowest terrain of its four children.
  for (int l = 1, side = m_grid.side / 2; l < m_levels; ++l, side /= 2) {
    const auto& ct = m_terrain[static_cast<std::size_t>(l - 1)];
    auto& t = m_terrain[static_cast<std::size_t>(l)];
    for (int y = 0; y < side; ++y)
      for (int x = 0; x < side; ++x) {
        const std::size_t c = static_cast<std::size_t>(2 * y) * (2 * side) + 2 * x;
        const std::size_t d = c + static_cast<std::size_t>(2 * side);
        t[static_cast<std::size_t>(y) * side + x] = std::min({ct[c], ct[c + 1], ct[d], ct[d + 1]});
      }
  }
}

CpuCarpet::CpuCarpet(const terrain::Terrain& terrain, const CarpetConfig& config, double particle_spacing)
    : Carpet(terrain, config, particle_spacing) {
  m_height.resize(static_cast<std::size_t>(m_levels));
  for (int l = 0, side = m_grid.side; l < m_levels; ++l, side /= 2)
    m_height[static_cast<std::size_t>(l)].assign(static_cast<std::size_t>(side) * side, k_dry);
  // Dry: the carpet lies on the terrain.
  const auto& ground = m_terrain[0];
  for (std::size_t c = 0; c < ground.size(); ++c)
    if (std::isfinite(ground[c])) m_height[0][c] = ground[c];
  m_velocity.assign(ground.size(), 0.0f);
  m_top_bits.assign(ground.size(), 0);
  propagate();
}

std::unique_ptr<Carpet> make_cpu_carpet(const terrain::Terrain& terrain, const CarpetConfig& config, double particle_spacing) {
  return std::make_unique<CpuCarpet>(terrain, config, particle_spacing);
}

void CpuCarpet::update(const sph::ParticleBatch& p, double datum, double dt) {
  // 1. Bin: the highest particle top (centre + s/2) per leaf.
  const std::uint32_t empty = physics::ordered_bits(k_dry);
  std::fill(m_top_bits.begin(), m_top_bits.end(), empty);
  const auto n = static_cast<std::int64_t>(p.size());
  const auto half = static_cast<float>(0.5 * m_spacing);
  const auto fdatum = static_cast<float>(datum);
  const physics::CarpetGrid grid = m_grid;
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    const std::uint32_t mine = physics::ordered_bits(p.z[i] + fdatum + half);
    physics::for_each_footprint_leaf(grid, p.x[i], p.y[i], [&](std::int64_t c) {
      physics::atomic_max_ordered(m_top_bits[static_cast<std::size_t>(c)], mine);
    });
  }
  // 2. Leaves: pushed up to the water top at once; where water has gone, fall under gravity.
  auto& h = m_height[0];
  const auto& ground = m_terrain[0];
  const auto g = static_cast<float>(m_config.gravity_m_s2);
  const auto fdt = static_cast<float>(dt);
#pragma omp parallel for schedule(static)
  for (int iy = 0; iy < m_grid.ny; ++iy)
    for (int ix = 0; ix < m_grid.nx; ++ix) {
      const std::size_t c = leaf(ix, iy);
      if (!std::isfinite(ground[c])) continue;
      physics::settle_leaf(ground[c], physics::from_ordered_bits(m_top_bits[c]), g, fdt, h[c], m_velocity[c]);
    }
  propagate();
}

void CpuCarpet::propagate() {
  // Bottom-up: a node holds the highest carpet of its four children.
  for (int l = 1, side = m_grid.side / 2; l < m_levels; ++l, side /= 2) {
    const auto& ch = m_height[static_cast<std::size_t>(l - 1)];
    auto& hh = m_height[static_cast<std::size_t>(l)];
    const int child_side = side * 2;
#pragma omp parallel for schedule(static) if (side >= 64)
    for (int y = 0; y < side; ++y)
      for (int x = 0; x < side; ++x) {
        const std::size_t a = static_cast<std::size_t>(2 * y) * child_side + 2 * x;
        const std::size_t b = a + static_cast<std::size_t>(child_side);
        hh[static_cast<std::size_t>(y) * side + x] = std::max({ch[a], ch[a + 1], ch[b], ch[b + 1]});
      }
  }
}

std::vector<WetCell> CpuCarpet::wet_cells() const {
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
    const int side = m_grid.side >> nd.level;
    const std::size_t c = static_cast<std::size_t>(nd.y) * side + nd.x;
    const float top = m_height[static_cast<std::size_t>(nd.level)][c];
    const float low = m_terrain[static_cast<std::size_t>(nd.level)][c];
    if (!(top > low + eps)) continue;  // dry below (or all padding)
    if (nd.level == 0) {
      if (nd.x < m_grid.nx && nd.y < m_grid.ny) out.push_back({nd.x, nd.y, top, top - low});
      continue;
    }
    for (int q = 3; q >= 0; --q) stack.push_back({nd.level - 1, 2 * nd.x + (q & 1), 2 * nd.y + (q >> 1)});
  }
  return out;
}

core::Grid<float> CpuCarpet::depth_on_dem() const {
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

core::Grid<float> CpuCarpet::surface_on_dem() const {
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

std::vector<float> CpuCarpet::save_state() const {
  std::vector<float> s(m_height[0]);
  s.insert(s.end(), m_velocity.begin(), m_velocity.end());
  return s;
}

void CpuCarpet::restore_state(const std::vector<float>& s) {
  const std::size_t n = m_height[0].size();
  if (s.size() != 2 * n) throw Error("carpet: checkpoint does not match this carpet's size");
  std::copy(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(n), m_height[0].begin());
  std::copy(s.begin() + static_cast<std::ptrdiff_t>(n), s.end(), m_velocity.begin());
  propagate();
}

}  // namespace rainflood::carpet
