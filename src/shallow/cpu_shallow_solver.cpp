// The CPU (OpenMP) backend of the shallow-water SPH engine. Every pass is a gather over a fixed,
// sorted neighbour order, so the results do not depend on the thread count (bit for bit).
//
// One step (symplectic Euler):
//   1. sort the particles by neighbour cell (a stable counting sort);
//   2. depth by summation with a variable h, per particle by fixed-point iteration;
//   3. forces: the variational pressure pairs, the raster's bed slope and Monaghan's artificial
//      viscosity, with mirror images across closed domain edges;
//   4. kick, point-implicit Manning friction, drift; walls reflect, open edges and nodata take the
//      particles that cross them as outflow;
//   5. split particles that spread too thin, merge those that crowd (volume exact, momentum kept).
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include "shallow/shallow_solver.hpp"
#include "sph/solver.hpp"

namespace rainflood::shallow {

namespace {

using physics::VolumeCount;
using physics::VolumeTotal;

constexpr float k_unit = static_cast<float>(physics::k_volume_unit_m3);
/// The most one particle may hold: half the 64-bit count (9.2e6 m3), so that a merge or a rain
/// share can never wrap around.
constexpr VolumeCount k_particle_volume_cap = VolumeCount{1} << 63;
constexpr std::uint32_t k_no_particle = std::numeric_limits<std::uint32_t>::max();

/// sum over a square lattice of spacing 1 of W(r, h = eta): 1.010 at eta = 1.3 (Wendland C2).
double square_lattice_sum(double eta) {
  double sum = 0;
  const int reach = static_cast<int>(std::ceil(2 * eta)) + 1;
  for (int m = -reach; m <= reach; ++m)
    for (int k = -reach; k <= reach; ++k)
      sum += physics::wendland2d(static_cast<float>(m * m + k * k), static_cast<float>(eta));
  return sum;
}

class CpuSolver final : public Solver {
public:
  CpuSolver(const terrain::Terrain& t, const ShallowConfig& c)
      : m_valid(t.valid), m_bed(sph::bed_elevations(t, 0.0)), m_manning(sph::manning_per_cell(t)), m_config(c) {
    m_p.gravity = static_cast<float>(c.gravity_m_s2);
    m_p.smoothing_ratio = static_cast<float>(c.smoothing_ratio);
    m_p.viscosity_alpha = static_cast<float>(c.viscosity_alpha);
    m_separating_share = static_cast<float>(c.viscosity_separating_share);
    m_p.manning_n = static_cast<float>(c.manning_n);
    m_p.friction_depth_min = static_cast<float>(c.friction_depth_min_m);
    m_p.cell_dx = static_cast<float>(t.dx);
    m_p.cell_dy = static_cast<float>(t.dy);
    m_p.nx = t.nx();
    m_p.ny = t.ny();
    m_p.edges_open = c.edges_open;
    m_p.nodata_open = c.nodata_open;
    m_cell_area = static_cast<float>(t.dx * t.dy);
    m_resolution = static_cast<float>(c.resolution_m > 0 ? c.resolution_m : std::sqrt(t.dx * t.dy));
    m_p.h_min = 0.25f * m_resolution;
    m_h_max = 2.0f * m_p.smoothing_ratio * m_resolution;
    m_splat_h = 0.6f * std::max(m_p.cell_dx, m_p.cell_dy);
    m_birth_volume = static_cast<VolumeCount>(std::llround(c.birth_depth_m * t.dx * t.dy / physics::k_volume_unit_m3));
    if (m_birth_volume == 0) m_birth_volume = 1;
    m_width = m_p.cell_dx * static_cast<float>(m_p.nx);
    m_height = m_p.cell_dy * static_cast<float>(m_p.ny);
    m_lattice_norm = static_cast<float>(1.0 / square_lattice_sum(c.smoothing_ratio));
    mark_near_nodata_walls();
  }

  [[nodiscard]] std::string backend_name() const override {
    return "cpu-openmp (" + std::to_string(omp_get_max_threads()) + " threads)";
  }

  void add_particles(const Particles& b) override {
    invalidate();
    const float h0 = m_p.smoothing_ratio * std::sqrt(m_cell_area);
    for (std::size_t k = 0; k < b.size(); ++k) {
      m_s.push(b.x[k], b.y[k], b.volume[k], b.u[k], b.v[k]);
      const float dk = k < b.d.size() && b.d[k] > 0 ? b.d[k] : static_cast<float>(b.volume[k]) * k_unit / m_cell_area;
      const float hk = k < b.h.size() && b.h[k] > 0 ? b.h[k] : h0;
      m_s.d.back() = dk;
      m_s.h.back() = std::clamp(hk, m_p.h_min, m_h_max);
      m_held += b.volume[k];
    }
    m_ax.resize(m_s.size(), 0.0f);
    m_ay.resize(m_s.size(), 0.0f);
  }

  [[nodiscard]] double stable_dt() override {
    const auto n = static_cast<std::int64_t>(m_s.size());
    float dt = std::numeric_limits<float>::infinity();
    const float cfl = static_cast<float>(m_config.cfl);
#pragma omp parallel for schedule(static) reduction(min : dt)
    for (std::int64_t i = 0; i < n; ++i)
      dt = std::min(dt, physics::particle_dt(m_s.h[i], m_s.u[i], m_s.v[i], m_s.d[i], m_ax[i], m_ay[i], m_p.gravity, cfl));
    return std::isfinite(dt) ? static_cast<double>(dt) : 60.0;
  }

  StepReport step(double dt_d) override {
    invalidate();
    StepReport r;
    r.dt = dt_d;
    const auto dt = static_cast<float>(dt_d);
    if (m_s.size() > 0) {
      sort_and_bin();
      depth_pass();
      force_pass();
      r.left = integrate(dt, r);
      split_and_merge(r);
    }
    m_time += dt_d;
    ++m_steps;
    return r;
  }

  [[nodiscard]] core::Grid<std::uint8_t> wet_cells() override {
    refresh_cover();
    core::Grid<std::uint8_t> wet(m_p.nx, m_p.ny, 0);
    for (std::size_t i = 0; i < m_s.size(); ++i) wet.data[dem_cell(m_s.x[i], m_s.y[i])] = 1;
    for (std::size_t c = 0; c < wet.size(); ++c)
      if (m_cover_owner[c] != k_no_particle) wet.data[c] = 1;
    return wet;
  }

  /// Adds `add` counts of rain to particle i, or returns false (and adds nothing) if that would pass
  /// the particle cap. Rain brings no horizontal momentum: the column slows as it gains mass.
  bool take_rain(std::size_t i, VolumeCount add) {
    if (m_s.volume[i] > k_particle_volume_cap - add) return false;
    const double keep = static_cast<double>(m_s.volume[i]) / static_cast<double>(m_s.volume[i] + add);
    m_s.u[i] = static_cast<float>(m_s.u[i] * keep);
    m_s.v[i] = static_cast<float>(m_s.v[i] * keep);
    m_s.d[i] = static_cast<float>(m_s.d[i] / keep);
    m_s.volume[i] += add;
    return true;
  }

  [[nodiscard]] std::string fmt_particle_cap_message() const {
    std::ostringstream msg;
    msg << "shallow-water SPH: at t = " << m_time << " s a particle would hold more than "
        << static_cast<double>(k_particle_volume_cap) * physics::k_volume_unit_m3
        << " m3, the most its 64-bit volume count keeps; expected a finer shallow.resolution_m (now " << m_resolution << " m)";
    return msg.str();
  }

  void add_cell_volume(const core::Grid<VolumeCount>& volume) override {
    refresh_cover();  // the footprints of the particles as wet_cells() saw them
    // Particles per cell, in their present order (deterministic).
    const std::size_t cells = volume.size();
    std::vector<std::uint32_t> count(cells, 0);
    std::vector<std::uint32_t> first(cells, std::numeric_limits<std::uint32_t>::max());
    for (std::size_t i = 0; i < m_s.size(); ++i) {
      const std::size_t c = dem_cell(m_s.x[i], m_s.y[i]);
      if (volume.data[c] == 0) continue;
      if (count[c]++ == 0) first[c] = static_cast<std::uint32_t>(i);
    }
    const auto n = static_cast<std::int64_t>(m_s.size());
    int too_full = 0;
#pragma omp parallel for schedule(static) reduction(max : too_full)
    for (std::int64_t i = 0; i < n; ++i) {
      const std::size_t c = dem_cell(m_s.x[i], m_s.y[i]);
      const VolumeCount add = volume.data[c];
      if (add == 0) continue;
      const VolumeCount share = add / count[c];
      const VolumeCount mine = share + (first[c] == static_cast<std::uint32_t>(i) ? add - share * count[c] : 0);
      if (!take_rain(static_cast<std::size_t>(i), mine)) too_full = 1;
    }
    // A cell with no particle centre but under a particle's footprint gives its rain to that particle
    // (cells in order, so the sums are the same on every run).
    for (std::size_t c = 0; c < cells && !too_full; ++c) {
      const VolumeCount add = volume.data[c];
      const std::uint32_t i = m_cover_owner[c];
      if (add == 0 || count[c] > 0 || i == k_no_particle) continue;
      if (!take_rain(i, add)) too_full = 1;
    }
    if (too_full) {
      invalidate();
      throw NumericalError(fmt_particle_cap_message());
    }
    Particles born;
    for (std::size_t c = 0; c < cells; ++c) {
      const VolumeCount add = volume.data[c];
      m_held += add;
      if (add == 0 || count[c] > 0 || m_cover_owner[c] != k_no_particle) continue;
      const int ix = static_cast<int>(c % static_cast<std::size_t>(m_p.nx));
      const int iy = static_cast<int>(c / static_cast<std::size_t>(m_p.nx));
      born.push((static_cast<float>(ix) + 0.5f) * m_p.cell_dx, (static_cast<float>(iy) + 0.5f) * m_p.cell_dy, add);
    }
    if (born.size()) {
      for (auto v : born.volume) m_held -= v;  // add_particles books them
      add_particles(born);
    }
    invalidate();  // the volumes changed: the maps and the footprints
  }

  [[nodiscard]] core::Grid<float> depth_map() override {
    refresh_maps();
    return m_depth_map;
  }
  [[nodiscard]] core::Grid<float> speed_map() override {
    refresh_maps();
    return m_speed_map;
  }

  [[nodiscard]] const Particles& particles() override { return m_s; }
  [[nodiscard]] std::int64_t particle_count() const override { return static_cast<std::int64_t>(m_s.size()); }
  [[nodiscard]] VolumeTotal held() const override { return m_held; }
  [[nodiscard]] VolumeTotal outflow() const override { return m_outflow; }
  [[nodiscard]] double time() const override { return m_time; }
  [[nodiscard]] std::int64_t splits() const override { return m_splits; }
  [[nodiscard]] std::int64_t merges() const override { return m_merges; }
  [[nodiscard]] VolumeCount birth_volume() const override { return m_birth_volume; }
  [[nodiscard]] double resolution_m() const override { return m_resolution; }

  [[nodiscard]] SolverState save_state() const override {
    SolverState s;
    s.particles = m_s;
    s.ax = m_ax;
    s.ay = m_ay;
    s.outflow = m_outflow;
    s.time = m_time;
    s.steps = m_steps;
    s.splits = m_splits;
    s.merges = m_merges;
    return s;
  }

  void restore_state(const SolverState& s) override {
    invalidate();
    m_s = s.particles;
    m_outflow = s.outflow;
    m_time = s.time;
    m_steps = s.steps;
    m_splits = s.splits;
    m_merges = s.merges;
    m_held = m_s.total_volume();
    m_ax = s.ax;
    m_ay = s.ay;
    m_ax.resize(m_s.size(), 0.0f);
    m_ay.resize(m_s.size(), 0.0f);
  }

private:
  void mark_near_nodata_walls() {
    m_near_nodata_wall = core::Grid<std::uint8_t>(m_p.nx, m_p.ny, 0);
    if (m_p.nodata_open) return;
    const int reach = static_cast<int>(std::ceil(2.0f * m_h_max / std::min(m_p.cell_dx, m_p.cell_dy))) + 1;
    for (int iy = 0; iy < m_p.ny; ++iy)
      for (int ix = 0; ix < m_p.nx; ++ix) {
        if (m_valid.at(ix, iy)) continue;
        for (int oy = -reach; oy <= reach; ++oy)
          for (int ox = -reach; ox <= reach; ++ox)
            if (inside(ix + ox, iy + oy)) m_near_nodata_wall.at(ix + ox, iy + oy) = 1;
      }
  }

  // --- cells -------------------------------------------------------------------------------------
  [[nodiscard]] std::size_t dem_cell(float x, float y) const {
    const int ix = std::clamp(static_cast<int>(std::floor(x / m_p.cell_dx)), 0, m_p.nx - 1);
    const int iy = std::clamp(static_cast<int>(std::floor(y / m_p.cell_dy)), 0, m_p.ny - 1);
    return static_cast<std::size_t>(iy) * static_cast<std::size_t>(m_p.nx) + static_cast<std::size_t>(ix);
  }
  [[nodiscard]] bool inside(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < m_p.nx && iy < m_p.ny; }
  [[nodiscard]] bool is_wall(int ix, int iy) const {
    if (!inside(ix, iy)) return !m_p.edges_open;
    return !m_valid.data[static_cast<std::size_t>(iy) * m_p.nx + ix] && !m_p.nodata_open;
  }
  [[nodiscard]] bool is_outflow(int ix, int iy) const {
    if (!inside(ix, iy)) return m_p.edges_open;
    return !m_valid.data[static_cast<std::size_t>(iy) * m_p.nx + ix] && m_p.nodata_open;
  }
  [[nodiscard]] float bed_at(float x, float y) const {
    physics::BedView b{m_bed.data.data(), m_valid.data.data(), nullptr, m_p.nx, m_p.ny, m_p.cell_dx, m_p.cell_dy};
    float gx = 0, gy = 0;
    return physics::bed_height(b, x, y, gx, gy);
  }
  [[nodiscard]] float manning_at(float x, float y) const {
    return m_manning.empty() ? m_p.manning_n : m_manning[dem_cell(x, y)];
  }

  // --- 1. sort ------------------------------------------------------------------------------------
  void sort_and_bin() {
    m_cover_fresh = false;  // the owners are particle indices, which the sort permutes
    float h_top = 0;
    for (float h : m_s.h) h_top = std::max(h_top, h);
    // Cells at least the largest h (so 2h fits two cells) and the splat's h, with room for h to grow.
    m_nb_size = std::max({1.25f * h_top, m_splat_h, m_p.h_min});
    m_nb_size = std::min(std::max(m_nb_size, m_splat_h), std::max(m_h_max, m_splat_h));
    m_nbx = std::max(1, static_cast<int>(std::ceil(m_width / m_nb_size)));
    m_nby = std::max(1, static_cast<int>(std::ceil(m_height / m_nb_size)));
    const std::size_t n = m_s.size();
    const std::size_t cells = static_cast<std::size_t>(m_nbx) * static_cast<std::size_t>(m_nby);
    m_start.assign(cells + 1, 0);
    m_key.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      m_key[i] = nb_cell(m_s.x[i], m_s.y[i]);
      ++m_start[m_key[i] + 1];
    }
    std::partial_sum(m_start.begin(), m_start.end(), m_start.begin());
    std::vector<std::uint32_t> fill(m_start.begin(), m_start.end() - 1);
    m_order.resize(n);
    for (std::size_t i = 0; i < n; ++i) m_order[fill[m_key[i]]++] = static_cast<std::uint32_t>(i);
    permute(m_s.x);
    permute(m_s.y);
    permute(m_s.u);
    permute(m_s.v);
    permute(m_s.d);
    permute(m_s.h);
    permute(m_s.volume);
    m_ax.resize(n, 0.0f);
    m_ay.resize(n, 0.0f);
    permute(m_ax);
    permute(m_ay);
    m_area.resize(n);
  }
  template <class T>
  void permute(std::vector<T>& a) {
    m_tmp_bytes.resize(a.size() * sizeof(T));
    T* tmp = reinterpret_cast<T*>(m_tmp_bytes.data());
    const auto n = static_cast<std::int64_t>(a.size());
#pragma omp parallel for schedule(static)
    for (std::int64_t k = 0; k < n; ++k) tmp[k] = a[m_order[k]];
    std::copy(tmp, tmp + n, a.begin());
  }
  [[nodiscard]] std::uint32_t nb_cell(float x, float y) const {
    const int cx = std::clamp(static_cast<int>(std::floor(x / m_nb_size)), 0, m_nbx - 1);
    const int cy = std::clamp(static_cast<int>(std::floor(y / m_nb_size)), 0, m_nby - 1);
    return static_cast<std::uint32_t>(cy * m_nbx + cx);
  }
  /// Calls f(c, cx, cy) for every neighbour cell within the box of half-width `radius` around (x, y), row by row.
  template <class F>
  void for_cells_within(float x, float y, float radius, const F& f) const {
    const int cx0 = std::max(0, static_cast<int>(std::floor((x - radius) / m_nb_size)));
    const int cx1 = std::min(m_nbx - 1, static_cast<int>(std::floor((x + radius) / m_nb_size)));
    const int cy0 = std::max(0, static_cast<int>(std::floor((y - radius) / m_nb_size)));
    const int cy1 = std::min(m_nby - 1, static_cast<int>(std::floor((y + radius) / m_nb_size)));
    for (int cy = cy0; cy <= cy1; ++cy)
      for (int cx = cx0; cx <= cx1; ++cx) f(static_cast<std::size_t>(cy) * m_nbx + cx, cx, cy);
  }
  /// Calls f(j) for every particle in the neighbour cells within `radius` of (x, y), in sorted order.
  template <class F>
  void for_near(float x, float y, float radius, const F& f) const {
    for_cells_within(x, y, radius, [&](std::size_t c, int, int) {
      for (std::uint32_t j = m_start[c]; j < m_start[c + 1]; ++j) f(j);
    });
  }
  /// Calls f(ix, iy, cx, cy) for every DEM cell (inside the grid or not) whose centre is within 2h.
  template <class F>
  void for_cells_near(float x, float y, float radius, const F& f) const {
    const int ix0 = static_cast<int>(std::floor((x - radius) / m_p.cell_dx - 0.5f)) + 1;
    const int ix1 = static_cast<int>(std::floor((x + radius) / m_p.cell_dx - 0.5f));
    const int iy0 = static_cast<int>(std::floor((y - radius) / m_p.cell_dy - 0.5f)) + 1;
    const int iy1 = static_cast<int>(std::floor((y + radius) / m_p.cell_dy - 0.5f));
    for (int iy = iy0; iy <= iy1; ++iy)
      for (int ix = ix0; ix <= ix1; ++ix)
        f(ix, iy, (static_cast<float>(ix) + 0.5f) * m_p.cell_dx, (static_cast<float>(iy) + 0.5f) * m_p.cell_dy);
  }

  // --- 2. depth -----------------------------------------------------------------------------------
  /// The share of the kernel W(., h) around (x, y) that lies in nodata wall cells, by a 3 x 3
  /// quadrature per cell; at most 0.75, so that a depth renormalised by it stays bounded. Closed
  /// domain edges are handled by mirror particles instead (depth_sum).
  [[nodiscard]] float nodata_wall_share(float x, float y, float h) const {
    if (!m_near_nodata_wall.data[dem_cell(x, y)]) return 0.0f;
    float share = 0;
    const float qx = m_p.cell_dx / 3.0f, qy = m_p.cell_dy / 3.0f;
    for_cells_near(x, y, 2.0f * h + m_p.cell_dx + m_p.cell_dy, [&](int ix, int iy, float xc, float yc) {
      if (!inside(ix, iy) || m_valid.data[static_cast<std::size_t>(iy) * m_p.nx + ix] || m_p.nodata_open) return;
      for (int sy = -1; sy <= 1; ++sy)
        for (int sx = -1; sx <= 1; ++sx) {
          const float rx = xc + static_cast<float>(sx) * qx - x, ry = yc + static_cast<float>(sy) * qy - y;
          share += qx * qy * physics::wendland2d(rx * rx + ry * ry, h);
        }
    });
    return std::min(share, 0.75f);
  }

  /// sum_j V_j W(x_i - x_j, h) [m], with the mirror images of the particles across closed domain edges
  /// (and corners) within reach, renormalised by the kernel's share in nodata walls.
  [[nodiscard]] float depth_sum(float xi, float yi, float h) const {
    const float reach = 2.0f * h;
    const Mirrors mirror = mirrors_for(xi, yi, reach);
    float sum = 0;
    for_near(xi, yi, reach, [&](std::uint32_t j) {
      const float xj = m_s.x[j], yj = m_s.y[j];
      const float vj = static_cast<float>(m_s.volume[j]) * k_unit;
      auto add = [&](float px, float py) {
        const float rx = px - xi, ry = py - yi;
        sum += vj * physics::wendland2d(rx * rx + ry * ry, h);
      };
      add(xj, yj);
      if (!mirror.any()) return;
      const float mx = mirror.x(xj, m_width), my = mirror.y(yj, m_height);
      if (mirror.in_x()) add(mx, yj);
      if (mirror.in_y()) add(xj, my);
      if (mirror.in_x() && mirror.in_y()) add(mx, my);
    });
    return sum / (1.0f - nodata_wall_share(xi, yi, h)) * m_lattice_norm;
  }

  /// Which closed domain edges lie within `reach` of a point: their mirror images take part in its sums.
  struct Mirrors {
    bool x0 = false, x1 = false, y0 = false, y1 = false;
    [[nodiscard]] bool in_x() const { return x0 || x1; }
    [[nodiscard]] bool in_y() const { return y0 || y1; }
    [[nodiscard]] bool any() const { return in_x() || in_y(); }
    [[nodiscard]] float x(float px, float width) const { return x0 ? -px : 2.0f * width - px; }
    [[nodiscard]] float y(float py, float height) const { return y0 ? -py : 2.0f * height - py; }
  };
  [[nodiscard]] Mirrors mirrors_for(float x, float y, float reach) const {
    Mirrors m;
    if (m_p.edges_open) return m;
    m.x0 = x < reach;
    m.x1 = !m.x0 && x > m_width - reach;
    m.y0 = y < reach;
    m.y1 = !m.y0 && y > m_height - reach;
    return m;
  }

  void depth_pass() {
    const auto n = static_cast<std::int64_t>(m_s.size());
    const float h_hi = m_nb_size;  // 2h must stay inside the two neighbour cells searched
#pragma omp parallel for schedule(dynamic, 256)
    for (std::int64_t i = 0; i < n; ++i) {
      const float xi = m_s.x[i], yi = m_s.y[i];
      const float vi = static_cast<float>(m_s.volume[i]) * k_unit;
      // Fixed-point iteration of d and h together, from the last step's h (2 to 3 rounds to 1e-3).
      float h = std::clamp(m_s.h[i], m_p.h_min, h_hi);
      float d = depth_sum(xi, yi, h);
      for (int it = 0; it < 2; ++it) {
        const float h_new = physics::smoothing_length_for(vi, d, m_p.smoothing_ratio, m_p.h_min, h_hi);
        if (std::fabs(h_new - h) <= 1e-3f * h) break;
        h = h_new;
        d = depth_sum(xi, yi, h);
      }
      m_s.d[i] = d;
      m_s.h[i] = h;
      m_area[i] = vi / d;
    }
    float h_top = 0;
    for (float hh : m_s.h) h_top = std::max(h_top, hh);
    m_h_top = h_top;
    // The largest h in each neighbour cell: a pair (i, j) interacts within h_i + h_j, so the force pass
    // skips the cells too far for any of their particles.
    m_cell_h.assign(static_cast<std::size_t>(m_nbx) * m_nby, 0.0f);
    for (std::size_t c = 0; c + 1 < m_start.size(); ++c)
      for (std::uint32_t j = m_start[c]; j < m_start[c + 1]; ++j) m_cell_h[c] = std::max(m_cell_h[c], m_s.h[j]);
  }

  /// Calls f(j) for every particle j that may lie within 2 max(h_i, h_j) of (x, y) (the support of the
  /// force pass's pair terms), in sorted order: the neighbour cells within 2 max(h_i, max h), less those
  /// farther than 2 max(h_i, their own max h).
  template <class F>
  void for_pairs(float x, float y, float hi, const F& f) const {
    for_reaching(x, y, 2.0f * std::max(hi, m_h_top), [&](std::size_t c) { return 2.0f * std::max(hi, m_cell_h[c]); }, f);
  }
  /// Calls f(j) for every particle j in the neighbour cells within `radius` of (x, y) whose box lies
  /// closer to (x, y) than reach(c) [m], in sorted order.
  template <class Reach, class F>
  void for_reaching(float x, float y, float radius, const Reach& reach_of, const F& f) const {
    for_cells_within(x, y, radius, [&](std::size_t c, int cx, int cy) {
      if (m_start[c] == m_start[c + 1]) return;
      // Distance from (x, y) to the cell's box.
      const float bx = std::max({0.0f, static_cast<float>(cx) * m_nb_size - x, x - static_cast<float>(cx + 1) * m_nb_size});
      const float by = std::max({0.0f, static_cast<float>(cy) * m_nb_size - y, y - static_cast<float>(cy + 1) * m_nb_size});
      const float reach = reach_of(c);
      if (bx * bx + by * by >= reach * reach) return;
      for (std::uint32_t j = m_start[c]; j < m_start[c + 1]; ++j) f(j);
    });
  }

  // --- 4. forces ----------------------------------------------------------------------------------
  void force_pass() {
    const auto n = static_cast<std::int64_t>(m_s.size());
    const float g = m_p.gravity, alpha = m_p.viscosity_alpha, separating = m_separating_share;
    const physics::BedView bed{m_bed.data.data(), m_valid.data.data(), nullptr, m_p.nx, m_p.ny, m_p.cell_dx, m_p.cell_dy};
#pragma omp parallel for schedule(dynamic, 256)
    for (std::int64_t i = 0; i < n; ++i) {
      const float xi = m_s.x[i], yi = m_s.y[i], ui = m_s.u[i], vi = m_s.v[i];
      const float hi = m_s.h[i], di = m_s.d[i];
      float ax = 0, ay = 0;
      const float reach = 2.0f * std::max(hi, m_h_top);  // the pair terms' support, 2 max(h_i, h_j)
      // One neighbour: a particle, or its mirror image across a closed edge (velocity reflected).
      auto neighbour = [&](float xj, float yj, float uj, float vj, std::uint32_t j) {
        const float rx = xj - xi, ry = yj - yi;
        const float r2 = rx * rx + ry * ry;
        if (r2 <= 0.0f) return;
        const float vol = static_cast<float>(m_s.volume[j]) * k_unit;
        const float hij = 0.5f * (hi + m_s.h[j]);
        float f = physics::shallow_pressure_pair(g, vol, r2, hi, m_s.h[j]);
        const float pi = physics::artificial_viscosity(alpha, g, rx, ry, r2, uj - ui, vj - vi, di, m_s.d[j], hij, separating);
        if (pi != 0.0f) f += vol * pi * physics::wendland2d_grad_factor(r2, hij);
        ax -= f * rx;
        ay -= f * ry;
      };
      const Mirrors mirror = mirrors_for(xi, yi, reach);
      for_pairs(xi, yi, hi, [&](std::uint32_t j) {
        const float xj = m_s.x[j], yj = m_s.y[j], uj = m_s.u[j], vj = m_s.v[j];
        if (j != static_cast<std::uint32_t>(i)) neighbour(xj, yj, uj, vj, j);
        if (!mirror.any()) return;
        const float mx = mirror.x(xj, m_width), my = mirror.y(yj, m_height);
        if (mirror.in_x()) neighbour(mx, yj, -uj, vj, j);
        if (mirror.in_y()) neighbour(xj, my, uj, -vj, j);
        if (mirror.in_x() && mirror.in_y()) neighbour(mx, my, -uj, -vj, j);
      });
      // The bed slope, from the raster (bilinear through the cell centres).
      float gx = 0, gy = 0;
      (void)physics::bed_height(bed, xi, yi, gx, gy);
      m_ax[i] = ax - g * gx;
      m_ay[i] = ay - g * gy;
    }
  }

  // --- 5. integrate -------------------------------------------------------------------------------
  std::int64_t integrate(float dt, StepReport& r) {
    const auto n = static_cast<std::int64_t>(m_s.size());
    m_leaving.assign(static_cast<std::size_t>(n), 0);
    float vmax = 0, dmax = 0;
    bool bad = false;
#pragma omp parallel for schedule(static) reduction(max : vmax, dmax) reduction(|| : bad)
    for (std::int64_t i = 0; i < n; ++i) {
      float u = m_s.u[i] + dt * m_ax[i];
      float v = m_s.v[i] + dt * m_ay[i];
      const float x0 = m_s.x[i], y0 = m_s.y[i];
      physics::manning_friction(u, v, dt, m_p.gravity, manning_at(x0, y0), m_s.d[i], m_p.friction_depth_min);
      float x = x0 + dt * u, y = y0 + dt * v;
      const int cx = static_cast<int>(std::floor(x / m_p.cell_dx)), cy = static_cast<int>(std::floor(y / m_p.cell_dy));
      if (is_outflow(cx, cy)) {
        m_leaving[i] = 1;
      } else {
        physics::reflect_at_walls(x0, y0, x, y, u, v, m_p.cell_dx, m_p.cell_dy,
                                  [this](int ax, int ay) { return is_wall(ax, ay) || is_outflow(ax, ay); });
      }
      if (!std::isfinite(u) || !std::isfinite(v) || !std::isfinite(x) || !std::isfinite(y)) bad = true;
      m_s.u[i] = u;
      m_s.v[i] = v;
      m_s.x[i] = x;
      m_s.y[i] = y;
      vmax = std::max(vmax, std::sqrt(u * u + v * v));
      dmax = std::max(dmax, m_s.d[i]);
    }
    if (bad) {
      std::ostringstream msg;
      msg << "shallow-water SPH: a non-finite velocity or position at t = " << m_time << " s (dt = " << dt
          << " s); expected a stable step: lower shallow.cfl";
      throw NumericalError(msg.str());
    }
    r.max_speed = vmax;
    r.max_depth = dmax;
    std::int64_t left = 0;
    for (std::int64_t i = 0; i < n; ++i)
      if (m_leaving[i]) {
        m_outflow += m_s.volume[i];
        m_held -= m_s.volume[i];
        ++left;
      }
    return left;  // split_and_merge removes them, after its search on this step's neighbour grid
  }

  /// Drops the particles marked in `gone`, keeping the order of the rest.
  void compact(const std::vector<std::uint8_t>& gone) {
    std::size_t k = 0;
    for (std::size_t i = 0; i < m_s.size(); ++i) {
      if (gone[i]) continue;
      if (k != i) {
        m_s.x[k] = m_s.x[i];
        m_s.y[k] = m_s.y[i];
        m_s.u[k] = m_s.u[i];
        m_s.v[k] = m_s.v[i];
        m_s.d[k] = m_s.d[i];
        m_s.h[k] = m_s.h[i];
        m_s.volume[k] = m_s.volume[i];
        m_area[k] = m_area[i];
        m_ax[k] = m_ax[i];
        m_ay[k] = m_ay[i];
      }
      ++k;
    }
    for (auto* a : {&m_s.x, &m_s.y, &m_s.u, &m_s.v, &m_s.d, &m_s.h, &m_area, &m_ax, &m_ay}) a->resize(k);
    m_s.volume.resize(k);
  }

  // --- 6. split and merge -------------------------------------------------------------------------
  void split_and_merge(StepReport& r) {
    const float res2 = m_resolution * m_resolution;
    const float a_max = static_cast<float>(m_config.split_area) * res2;
    const float a_min = static_cast<float>(m_config.merge_area) * res2;
    const std::size_t n = m_s.size();
    auto free_cell = [this](float x, float y) {
      const int cx = static_cast<int>(std::floor(x / m_p.cell_dx)), cy = static_cast<int>(std::floor(y / m_p.cell_dy));
      return !is_wall(cx, cy) && !is_outflow(cx, cy);
    };
    // Merge (serial, in order: deterministic): a crowded particle joins its nearest free neighbour.
    // The particles that left this step are dropped with the merged ones.
    std::vector<std::uint8_t>& gone = m_leaving;
    int merges = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (gone[i] || !(m_area[i] < a_min)) continue;
      const float xi = m_s.x[i], yi = m_s.y[i];
      // The nearest neighbour within reach of a small particle too (whose own h is small).
      const float reach = std::max(m_s.h[i], m_resolution);
      std::uint32_t best = std::numeric_limits<std::uint32_t>::max();
      float best_r2 = reach * reach;
      for_near(xi, yi, reach, [&](std::uint32_t j) {
        if (j == i || j >= n || gone[j]) return;
        const float rx = m_s.x[j] - xi, ry = m_s.y[j] - yi;
        const float r2 = rx * rx + ry * ry;
        if (r2 < best_r2 || (r2 == best_r2 && j < best)) {
          best_r2 = r2;
          best = j;
        }
      });
      if (best == std::numeric_limits<std::uint32_t>::max()) continue;
      const std::size_t j = best;
      if (m_s.volume[i] > k_particle_volume_cap - m_s.volume[j]) continue;  // the pair would pass the cap: keep both
      const double vi = static_cast<double>(m_s.volume[i]), vj = static_cast<double>(m_s.volume[j]), v = vi + vj;
      const auto x = static_cast<float>((vi * xi + vj * m_s.x[j]) / v);
      const auto y = static_cast<float>((vi * yi + vj * m_s.y[j]) / v);
      if (!free_cell(x, y)) continue;
      m_s.x[i] = x;
      m_s.y[i] = y;
      m_s.u[i] = static_cast<float>((vi * m_s.u[i] + vj * m_s.u[j]) / v);
      m_s.v[i] = static_cast<float>((vi * m_s.v[i] + vj * m_s.v[j]) / v);
      m_s.d[i] = static_cast<float>((vi * m_s.d[i] + vj * m_s.d[j]) / v);
      m_s.h[i] = std::max(m_s.h[i], m_s.h[j]);
      m_s.volume[i] += m_s.volume[j];
      m_area[i] = static_cast<float>(v * k_unit) / m_s.d[i];
      gone[j] = 1;
      ++merges;
    }
    if (merges || r.left) compact(gone);
    // Split: a particle spread thinner than a_max over the ground, with volume enough for seven births.
    int splits = 0;
    const std::size_t m = m_s.size();
    const float pi3 = 1.04719755f;
    for (std::size_t i = 0; i < m; ++i) {
      if (!(m_area[i] > a_max) || m_s.volume[i] < 7 * m_birth_volume) continue;
      const float radius = physics::k_split_radius * m_s.h[i];
      bool room = true;
      for (int k = 0; k < 6 && room; ++k)
        room = free_cell(m_s.x[i] + radius * std::cos(pi3 * static_cast<float>(k)), m_s.y[i] + radius * std::sin(pi3 * static_cast<float>(k)));
      if (!room) continue;
      const VolumeCount total = m_s.volume[i];
      const auto side = static_cast<VolumeCount>(static_cast<double>(total) * (1.0 - physics::k_split_centre_share) / 6.0);
      const float h = physics::k_split_h_ratio * m_s.h[i];
      for (int k = 0; k < 6; ++k) {
        m_s.push(m_s.x[i] + radius * std::cos(pi3 * static_cast<float>(k)), m_s.y[i] + radius * std::sin(pi3 * static_cast<float>(k)), side, m_s.u[i], m_s.v[i]);
        m_s.d.back() = m_s.d[i];
        m_s.h.back() = h;
        m_area.push_back(m_area[i] / 7.0f);
        m_ax.push_back(m_ax[i]);
        m_ay.push_back(m_ay[i]);
      }
      m_s.volume[i] = total - 6 * side;
      m_s.h[i] = h;
      m_area[i] /= 7.0f;
      ++splits;
    }
    m_splits += splits;
    m_merges += merges;
    r.splits = splits;
    r.merges = merges;
  }

  // --- maps -----------------------------------------------------------------------------------------
  /// Each particle's volume spread over the valid cells within 2 h of it whose bed lies below its
  /// surface (so a pond's water stays off its banks), by W normalised to 1: the volume under the map is
  /// the particles' (to rounding). A particle whose kernel meets no such cell centre keeps its volume in
  /// its own cell. A gather per cell, so deterministic. speed: the volume-weighted |u| instead.
  /// Both maps in one pass, once per state of the particles (a step, new water or a restore invalidates them).
  void invalidate() {
    m_maps_fresh = false;
    m_cover_fresh = false;
  }
  /// Each valid DEM cell whose centre lies within a particle's footprint (the disc of its area V / d
  /// around it) and whose bed lies below that particle's surface: the nearest such particle (the
  /// lower index on a tie), else k_no_particle.
  void refresh_cover() {
    if (m_cover_fresh) return;
    const std::size_t cells = static_cast<std::size_t>(m_p.nx) * static_cast<std::size_t>(m_p.ny);
    m_cover_owner.assign(cells, k_no_particle);
    std::vector<float> best(cells, std::numeric_limits<float>::infinity());
    refresh_surfaces();
    for (std::size_t i = 0; i < m_s.size(); ++i) {
      const float area = m_s.d[i] > 0 ? static_cast<float>(m_s.volume[i]) * k_unit / m_s.d[i] : 0.0f;
      const float r = std::sqrt(area / static_cast<float>(M_PI));
      const float xi = m_s.x[i], yi = m_s.y[i];
      for_cells_near(xi, yi, r, [&](int ix, int iy, float xc, float yc) {
        if (!splat_target(i, ix, iy)) return;
        const float r2 = (xc - xi) * (xc - xi) + (yc - yi) * (yc - yi);
        const std::size_t c = static_cast<std::size_t>(iy) * m_p.nx + ix;
        if (r2 <= r * r && r2 < best[c]) {
          best[c] = r2;
          m_cover_owner[c] = static_cast<std::uint32_t>(i);
        }
      });
    }
    m_cover_fresh = true;
  }

  void refresh_maps() {
    if (m_maps_fresh) return;
    m_depth_map = core::Grid<float>(m_p.nx, m_p.ny, 0.0f);
    m_speed_map = core::Grid<float>(m_p.nx, m_p.ny, 0.0f);
    m_maps_fresh = true;
    const std::size_t n = m_s.size();
    if (n == 0) return;
    sort_and_bin();  // the maps follow the particles as they are now
    refresh_surfaces();
    std::vector<float> norm(n, 0.0f);
    const auto ni = static_cast<std::int64_t>(n);
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < ni; ++i) {
      float s = 0;
      const float h = splat_h(i);
      for_cells_near(m_s.x[i], m_s.y[i], 2.0f * h, [&](int ix, int iy, float xc, float yc) {
        if (!splat_target(static_cast<std::size_t>(i), ix, iy)) return;
        const float rx = xc - m_s.x[i], ry = yc - m_s.y[i];
        s += physics::wendland2d(rx * rx + ry * ry, h);
      });
      norm[i] = s > 0 ? 1.0f / s : 0.0f;
    }
    // The splat's reach per neighbour cell, 2 max splat_h of its particles, so that a DEM cell visits
    // only the neighbour cells whose particles can reach it.
    std::vector<float> bin_reach(m_start.size() - 1, 0.0f);
    float h_top = m_splat_h;
    for (std::size_t b = 0; b < bin_reach.size(); ++b)
      for (std::uint32_t j = m_start[b]; j < m_start[b + 1]; ++j) bin_reach[b] = std::max(bin_reach[b], 2.0f * splat_h(j));
    for (float r : bin_reach) h_top = std::max(h_top, 0.5f * r);
    const auto cells = static_cast<std::int64_t>(m_depth_map.size());
#pragma omp parallel for schedule(dynamic, 1024)
    for (std::int64_t c = 0; c < cells; ++c) {
      if (!m_valid.data[c]) continue;
      const int ix = static_cast<int>(c % m_p.nx), iy = static_cast<int>(c / m_p.nx);
      const float xc = (static_cast<float>(ix) + 0.5f) * m_p.cell_dx, yc = (static_cast<float>(iy) + 0.5f) * m_p.cell_dy;
      double vol = 0, mom = 0;
      for_reaching(xc, yc, 2.0f * h_top, [&](std::size_t b) { return bin_reach[b]; }, [&](std::uint32_t j) {
        double w = 0;
        if (norm[j] > 0) {
          if (!splat_target(j, ix, iy)) return;
          const float rx = m_s.x[j] - xc, ry = m_s.y[j] - yc, h = splat_h(j);
          w = static_cast<double>(physics::wendland2d(rx * rx + ry * ry, h)) * norm[j];
        } else if (dem_cell(m_s.x[j], m_s.y[j]) == static_cast<std::size_t>(c)) {
          w = 1.0;
        }
        w *= static_cast<double>(m_s.volume[j]) * physics::k_volume_unit_m3;
        vol += w;
        mom += w * std::sqrt(static_cast<double>(m_s.u[j]) * m_s.u[j] + static_cast<double>(m_s.v[j]) * m_s.v[j]);
      });
      m_speed_map.data[c] = vol > 0 ? static_cast<float>(mom / vol) : 0.0f;
      m_depth_map.data[c] = static_cast<float>(vol / m_cell_area);
    }
  }
  /// The splat's smoothing length of particle i [m]: its own h, at least the DEM cell's reach.
  [[nodiscard]] float splat_h(std::int64_t i) const { return std::max(m_s.h[i], m_splat_h); }
  /// Whether particle j's water may be drawn on cell (ix, iy): a valid cell whose bed lies below the
  /// particle's surface.
  [[nodiscard]] bool splat_target(std::size_t j, int ix, int iy) const {
    if (!inside(ix, iy)) return false;
    const std::size_t c = static_cast<std::size_t>(iy) * m_p.nx + ix;
    return m_valid.data[c] && m_bed.data[c] < m_eta[j];
  }
  /// The surfaces eta = d + b of the particles where they are now (after a step's drift).
  void refresh_surfaces() {
    m_eta.resize(m_s.size());
    const auto n = static_cast<std::int64_t>(m_s.size());
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < n; ++i) m_eta[i] = m_s.d[i] + bed_at(m_s.x[i], m_s.y[i]);
  }

  core::Grid<std::uint8_t> m_valid;
  core::Grid<float> m_bed;  ///< [m] elevations, nodata filled (sph::bed_elevations at datum 0)
  std::vector<float> m_manning;
  ShallowConfig m_config;
  physics::ShallowParams m_p{};
  float m_cell_area = 1, m_resolution = 1, m_h_max = 1, m_splat_h = 1;
  VolumeCount m_birth_volume = 1;

  Particles m_s;
  std::vector<float> m_area, m_eta, m_ax, m_ay;
  std::vector<std::uint8_t> m_leaving;
  std::vector<std::uint32_t> m_start, m_key, m_order;
  std::vector<unsigned char> m_tmp_bytes;
  core::Grid<float> m_depth_map, m_speed_map;
  bool m_maps_fresh = false;  ///< the maps belong to the particles as they are
  bool m_cover_fresh = false;  ///< m_cover_owner belongs to the particles as they are
  std::vector<std::uint32_t> m_cover_owner;  ///< per DEM cell: the particle whose footprint takes its rain, or k_no_particle
  float m_separating_share = 0.3f;  ///< of alpha, for pairs moving apart
  float m_nb_size = 1;
  float m_h_top = 1;  ///< the largest h of the last depth pass [m]
  std::vector<float> m_cell_h;  ///< the largest h per neighbour cell [m]
  float m_width = 1, m_height = 1;  ///< of the domain [m]
  float m_lattice_norm = 1;  ///< 1 / sum_j W on the square lattice at this smoothing ratio: a lattice has its depth exactly
  core::Grid<std::uint8_t> m_near_nodata_wall;  ///< cells within reach of a closed nodata cell
  int m_nbx = 1, m_nby = 1;

  VolumeTotal m_held = 0, m_outflow = 0;
  double m_time = 0;
  std::uint64_t m_steps = 0;
  std::int64_t m_splits = 0, m_merges = 0;
};

}  // namespace

void Particles::push(float px, float py, VolumeCount vol, float pu, float pv) {
  x.push_back(px);
  y.push_back(py);
  u.push_back(pu);
  v.push_back(pv);
  d.push_back(0.0f);
  h.push_back(0.0f);
  volume.push_back(vol);
}

void Particles::clear() { *this = Particles{}; }

VolumeTotal Particles::total_volume() const {
  VolumeTotal t = 0;
  for (auto count : volume) t += count;
  return t;
}

double cpu_bytes_per_particle() {
  // x y u v d h (6 floats) + volume (8) + area eta ax ay (4 floats) + key, order (8) + sort scratch (8)
  return 6 * 4 + 8 + 4 * 4 + 8 + 8;
}

std::unique_ptr<Solver> make_cpu_solver(const terrain::Terrain& terrain, const ShallowConfig& config) {
  validate(config);
  return std::make_unique<CpuSolver>(terrain, config);
}

}  // namespace rainflood::shallow
