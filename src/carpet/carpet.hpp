#pragma once
// The carpet (paper II-C after [19], DESIGN.md §4): a height field over the domain, finer than the DEM
// (default 4 x 4 carpet cells per DEM cell), on a full quadtree. Each node keeps the lowest terrain
// below it, its carpet height and a velocity. Per update: the particles are binned into the leaves,
// a leaf is pushed up to its highest particle top, or falls under gravity where the water has gone;
// heights propagate bottom-up, and a traversal that skips dry subtrees emits the wet, visible cells.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/grid.hpp"
#include "physics/carpet_cell.hpp"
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

/// The carpet, as the coupling, the products and the preview see it; CpuCarpet below and the CUDA
/// carpet (kernels/carpet_cuda.cu) behind it, chosen in src/backends/. Both share the layout, the leaf
/// terrain and the per-leaf physics (physics/carpet_cell.hpp), and agree bit for bit.
class Carpet {
public:
  virtual ~Carpet() = default;
  Carpet(const Carpet&) = delete;
  Carpet& operator=(const Carpet&) = delete;

  [[nodiscard]] virtual std::string backend_name() const = 0;
  /// Bins the particles (solver frame, z above `datum`) into the cells under their footprints and
  /// updates the heights over dt [s].
  virtual void update(const sph::ParticleBatch& particles, double datum, double dt) = 0;
  /// The wet, visible cells (CPU: by the pruned quadtree traversal, depth first; CUDA: row-major).
  [[nodiscard]] virtual std::vector<WetCell> wet_cells() const = 0;
  /// Mean water depth per DEM cell [m] (volume-preserving average of its carpet cells), NaN at nodata.
  [[nodiscard]] virtual core::Grid<float> depth_on_dem() const = 0;
  /// Highest carpet height per DEM cell [m, absolute]: the rain's collision surface (terrain where dry).
  [[nodiscard]] virtual core::Grid<float> surface_on_dem() const = 0;
  /// State for checkpoints: leaf heights [m], then leaf velocities [m/s], each side^2.
  [[nodiscard]] virtual std::vector<float> save_state() const = 0;
  virtual void restore_state(const std::vector<float>& state) = 0;

  [[nodiscard]] int nx() const { return m_grid.nx; }
  [[nodiscard]] int ny() const { return m_grid.ny; }
  [[nodiscard]] int side() const { return m_grid.side; }
  [[nodiscard]] double cell_dx() const { return m_grid.cdx; }
  [[nodiscard]] double cell_dy() const { return m_grid.cdy; }
  [[nodiscard]] int levels() const { return m_levels; }
  [[nodiscard]] int cells_per_dem_cell() const { return m_k; }
  [[nodiscard]] const physics::CarpetGrid& grid() const { return m_grid; }
  [[nodiscard]] const CarpetConfig& config() const { return m_config; }
  [[nodiscard]] double particle_spacing() const { return m_spacing; }
  /// Lowest terrain per node, level 0 = leaves (side^2, +inf on padding and nodata) up to the root.
  [[nodiscard]] const std::vector<std::vector<float>>& terrain_levels() const { return m_terrain; }
  [[nodiscard]] float leaf_terrain(int ix, int iy) const { return m_terrain[0][leaf(ix, iy)]; }

protected:
  /// @param terrain the run's terrain (metric grid); @param particle_spacing s [m]
  Carpet(const terrain::Terrain& terrain, const CarpetConfig& config, double particle_spacing);
  [[nodiscard]] std::size_t leaf(int ix, int iy) const {
    return static_cast<std::size_t>(iy) * static_cast<std::size_t>(m_grid.side) + static_cast<std::size_t>(ix);
  }

  const terrain::Terrain& m_t;
  CarpetConfig m_config;
  double m_spacing;  ///< particle spacing s [m]
  int m_k;          ///< carpet cells per DEM cell side
  int m_levels;     ///< level 0 = leaves (side^2), level L-1 = root (1)
  physics::CarpetGrid m_grid;
  std::vector<std::vector<float>> m_terrain;
};

/// The CPU (OpenMP) carpet, with the quadtree of carpet heights on the host.
class CpuCarpet final : public Carpet {
public:
  CpuCarpet(const terrain::Terrain& terrain, const CarpetConfig& config, double particle_spacing);

  [[nodiscard]] std::string backend_name() const override { return "cpu-openmp"; }
  void update(const sph::ParticleBatch& particles, double datum, double dt) override;
  [[nodiscard]] std::vector<WetCell> wet_cells() const override;
  [[nodiscard]] core::Grid<float> depth_on_dem() const override;
  [[nodiscard]] core::Grid<float> surface_on_dem() const override;
  [[nodiscard]] std::vector<float> save_state() const override;
  void restore_state(const std::vector<float>& state) override;

  /// Nodes the last traversal visited (a dry subtree costs one visit).
  [[nodiscard]] std::int64_t last_visits() const { return m_visits; }
  [[nodiscard]] float leaf_height(int ix, int iy) const { return m_height[0][leaf(ix, iy)]; }
  [[nodiscard]] float leaf_velocity(int ix, int iy) const { return m_velocity[leaf(ix, iy)]; }

private:
  void propagate();

  std::vector<std::vector<float>> m_height;  ///< per level: highest carpet height below
  std::vector<float> m_velocity;             ///< leaves only [m/s], downwards
  std::vector<std::uint32_t> m_top_bits;
  mutable std::int64_t m_visits = 0;
};

std::unique_ptr<Carpet> make_cpu_carpet(const terrain::Terrain& terrain, const CarpetConfig& config, double particle_spacing);

}  // namespace rainflood::carpet
