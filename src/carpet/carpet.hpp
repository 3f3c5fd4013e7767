#pragma once
// The carpet (paper II-C after [19], DESIGN.md §4): a height field over the domain, finer than the DEM
// (default 4 x 4 carpet cells per DEM cell), on a full quadtree. Each node keeps the lowest terrain
// below it, its carpet height and a velocity. Per update: the particles are binned into the leaves,
// a leaf is pushed up to its highest particle top, or falls under gravity where the water has gone;
// heights propagate bottom-up, and a traversal that skips dry subtrees emits the wet, visible cells.
#include <cstdint>
#include <vector>

#include "core/grid.hpp"
#include "sph/solver.hpp"
#include "terrain/terrain.hpp"

namespace rainflood::carpet {

struct CarpetConfig {
  int cells_per_dem_cell = 4;  ///< per side (paper: 2048^2 over 512^2)
  double gravity_m_s2 = 9.81;
  double wet_threshold_m = 1e-3;  ///< a cell is wet where carpet - terrain exceeds this [m]
  double footprint_per_s = 1.0;   ///< a particle covers the carpet cells whose centres lie within this x s
                                  ///< (>= 1/sqrt(2), so that a layer at spacing s leaves no gap)
};

/// One emitted wet cell.
struct WetCell {
  int ix, iy;      ///< carpet cell
  float height;    ///< carpet height [m, absolute]
  float depth;     ///< height - terrain [m]
};

class Carpet {
public:
  /// @param terrain the run's terrain (metric grid); @param particle_spacing s [m]
  Carpet(const terrain::Terrain& terrain, const CarpetConfig& config, double particle_spacing);

  /// Bins the particles (solver frame, z above `datum`) into the cells under their footprints and
  /// updates the heights over dt [s].
  void update(const sph::ParticleBatch& particles, double datum, double dt);

  /// The wet, visible cells, by the pruned quadtree traversal.
  [[nodiscard]] std::vector<WetCell> wet_cells() const;
  /// Nodes the last traversal visited (a dry subtree costs one visit).
  [[nodiscard]] std::int64_t last_visits() const { return m_visits; }

  /// Mean water depth per DEM cell [m] (volume-preserving average of its carpet cells).
  [[nodiscard]] core::Grid<float> depth_on_dem() const;
  /// Highest carpet height per DEM cell [m, absolute]: the rain's collision surface (terrain where dry).
  [[nodiscard]] core::Grid<float> surface_on_dem() const;

  [[nodiscard]] int nx() const { return m_nx; }
  [[nodiscard]] int ny() const { return m_ny; }
  [[nodiscard]] double cell_dx() const { return m_cdx; }
  [[nodiscard]] double cell_dy() const { return m_cdy; }
  [[nodiscard]] const std::vector<float>& heights() const { return m_height[0]; }  ///< leaves, row-major nx * ny of the padded square
  [[nodiscard]] float leaf_height(int ix, int iy) const { return m_height[0][leaf(ix, iy)]; }
  [[nodiscard]] float leaf_terrain(int ix, int iy) const { return m_terrain[0][leaf(ix, iy)]; }
  [[nodiscard]] float leaf_velocity(int ix, int iy) const { return m_velocity[leaf(ix, iy)]; }
  [[nodiscard]] int levels() const { return m_levels; }

  /// State for checkpoints: leaf heights and velocities.
  [[nodiscard]] std::vector<float> save_state() const;
  void restore_state(const std::vector<float>& state);

private:
  [[nodiscard]] std::size_t leaf(int ix, int iy) const {
    return static_cast<std::size_t>(iy) * static_cast<std::size_t>(m_side) + static_cast<std::size_t>(ix);
  }
  void propagate();

  const terrain::Terrain& m_t;
  CarpetConfig m_config;
  double m_spacing;
  int m_k;          ///< carpet cells per DEM cell side
  int m_nx, m_ny;   ///< carpet cells over the domain
  int m_side;       ///< padded power-of-two side of the quadtree
  int m_levels;     ///< level 0 = leaves (m_side^2), level L-1 = root (1)
  double m_cdx, m_cdy;
  // Per level, row-major on that level's side: lowest terrain, highest carpet height below.
  std::vector<std::vector<float>> m_terrain;
  std::vector<std::vector<float>> m_height;
  std::vector<float> m_velocity;  ///< leaves only [m/s], downwards
  std::vector<std::uint32_t> m_top_bits;
  mutable std::int64_t m_visits = 0;
};

}  // namespace rainflood::carpet
