// The CPU (OpenMP) backend of the shallow-water SPH engine. Every pass is a gather over a fixed,
// sorted neighbour order, so the results do not depend on the thread count (bit for bit).
//
// Over MPI ranks (issue 22, docs/parallel.md) each rank owns a strip of DEM rows and the particles in
// it, and sees the other ranks' particles within reach (the halo) for the passes; the canonical order
// within a neighbour cell and a merge that reads only its neighbourhood make every rank count give the
// one-rank numbers, bit for bit.
//
// One step (symplectic Euler):
//   1. sort the particles by neighbour cell (a counting sort), within a cell in the canonical order;
//   2. depth by summation with a variable h, per particle by fixed-point iteration;
//   3. forces: the variational pressure pairs, the raster's bed slope and Monaghan's artificial
//      viscosity, with mirror images across closed domain edges;
//   4. kick, implicit Manning friction, drift; walls reflect, open edges and nodata take the
//      particles that cross them as outflow;
//   5. merge the particles that crowd (a matching, as on the GPU), split those that spread too thin
//      (volume exact, momentum kept); particles that crossed into another rank's rows move there.
// Passes 2 to 4 may run on a GPU instead (ParticlePasses, a rank per GPU): the same functions on the
// same sorted particles; everything else stays here.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <tuple>
#include <utility>

#include "parallel/comm.hpp"
#include "physics/shallow_passes.hpp"
#include "shallow/particle_passes.hpp"
#include "shallow/shallow_solver.hpp"
#include "shallow/strips.hpp"
#include "shallow/surface_map.hpp"
#include "sph/solver.hpp"

namespace rainflood::shallow {

namespace {

using physics::VolumeCount;
using physics::VolumeTotal;

using physics::k_particle_volume_cap;
constexpr std::uint32_t k_no_particle = physics::k_no_shallow_particle;

class CpuSolver final : public Solver {
public:
  CpuSolver(const terrain::Terrain& t, const ShallowConfig& c, std::shared_ptr<parallel::Comm> comm,
            std::unique_ptr<ParticlePasses> passes)
      : m_valid(t.valid), m_bed(sph::bed_elevations(t, 0.0)), m_manning(sph::manning_per_cell(t)), m_config(c),
        m_k(solver_constants(t, c)), m_p(m_k.params), m_comm(comm ? std::move(comm) : parallel::local_comm()),
        m_strips(Strips::even(m_p.ny, m_comm->size())), m_passes(std::move(passes)), m_surface_map(m_p.nx, m_p.ny) {
    m_near_nodata_wall = near_nodata_walls(m_valid, m_p.nodata_open, m_k.h_max, m_p.cell_dx, m_p.cell_dy);
    if (m_k.adapt.on) set_up_adaptive_grids();
    m_valid_in_row.assign(static_cast<std::size_t>(m_p.ny), 0);
    for (std::size_t c2 = 0; c2 < m_valid.size(); ++c2) m_valid_in_row[c2 / static_cast<std::size_t>(m_p.nx)] += m_valid.data[c2];
    if (m_passes) m_passes->bind(terrain_view(), m_p);
  }

  [[nodiscard]] std::string backend_name() const override {
    std::string name = "cpu-openmp (" + std::to_string(omp_get_max_threads()) + " threads)";
    if (m_passes) name = m_passes->name() + " + " + name;
    if (ranks() > 1) name += " x " + std::to_string(ranks()) + " MPI ranks";
    return name;
  }

  void add_particles(const Particles& b) override {
    invalidate();
    const Particles in = prepared_particles(b, m_k);
    for (std::size_t k = 0; k < in.size(); ++k) {
      if (owns(in.y[k])) m_s.push_copy(in, k);  // every rank is given the same list: each keeps its own
    }
    m_ax.resize(m_s.size(), 0.0f);
    m_ay.resize(m_s.size(), 0.0f);
    sync_totals(nullptr);
  }

  [[nodiscard]] double stable_dt() override {
    const auto n = static_cast<std::int64_t>(m_s.size());
    float dt = std::numeric_limits<float>::infinity();
    const float cfl = static_cast<float>(m_config.cfl);
    const physics::ShallowParticlesView p = particles_view();
    const physics::ShallowTerrainView t = terrain_view();
#pragma omp parallel for schedule(static) reduction(min : dt)
    for (std::int64_t i = 0; i < n; ++i) dt = std::min(dt, physics::shallow_particle_dt(p, t, m_p, cfl, i));
    const double all = m_comm->min(static_cast<double>(dt));
    return std::isfinite(all) ? all : 60.0;
  }

  StepReport step(double dt_d) override {
    invalidate();
    StepReport r;
    r.dt = dt_d;
    const auto dt = static_cast<float>(dt_d);
    if (m_count_all > 0) {
      if (ranks() > 1 && m_steps % k_rebalance_steps == 0) rebalance();
      const NeighbourCells cells = neighbour_cells_for(m_comm->max(largest_h()), m_k);
      attach_halo(step_halo_width(cells.size));
      sort_and_bin(cells);
      depth_pass();
      force_pass();
      integrate(dt, r);
      merge_drop_and_split(r);
      migrate();
    }
    m_time += dt_d;
    ++m_steps;
    sync_totals(&r);
    return r;
  }

  [[nodiscard]] core::Grid<std::uint8_t> wet_cells() override {
    core::Grid<std::uint8_t> wet(m_p.nx, m_p.ny, 0);
    attach_halo(cover_halo_width());
    refresh_cover();
    for (std::size_t i = 0; i < m_s.size(); ++i)
      if (!is_halo(i)) wet.data[dem_cell(m_s.x[i], m_s.y[i])] = 1;
    for (std::size_t c = 0; c < wet.size(); ++c)
      if (m_cover_owner[c] != k_no_particle) wet.data[c] = 1;
    detach_halo();
    m_comm->max(wet.data);  // each rank filled its own rows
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

  void add_cell_volume(const core::Grid<VolumeCount>& volume) override {
    attach_halo(cover_halo_width());
    refresh_cover();  // the footprints of the particles as wet_cells() saw them
    // Particles per cell, and the first of them in the canonical order (it takes the remainder).
    const std::size_t cells = volume.size();
    const std::size_t row0 = static_cast<std::size_t>(my_first_row()) * m_p.nx, row1 = static_cast<std::size_t>(my_end_row()) * m_p.nx;
    std::vector<std::uint32_t> count(cells, 0);
    std::vector<std::uint32_t> first(cells, k_no_particle);
    for (std::size_t i = 0; i < m_s.size(); ++i) {
      if (is_halo(i)) continue;
      const std::size_t c = dem_cell(m_s.x[i], m_s.y[i]);
      if (volume.data[c] == 0) continue;
      ++count[c];
      if (first[c] == k_no_particle || comes_first(static_cast<std::uint32_t>(i), first[c])) first[c] = static_cast<std::uint32_t>(i);
    }
    const auto n = static_cast<std::int64_t>(m_s.size());
    int too_full = 0;
#pragma omp parallel for schedule(static) reduction(max : too_full)
    for (std::int64_t i = 0; i < n; ++i) {
      if (is_halo(static_cast<std::size_t>(i))) continue;
      const std::size_t c = dem_cell(m_s.x[i], m_s.y[i]);
      const VolumeCount add = volume.data[c];
      if (add == 0) continue;
      const VolumeCount share = add / count[c];
      const VolumeCount mine = share + (first[c] == static_cast<std::uint32_t>(i) ? add - share * count[c] : 0);
      if (!take_rain(static_cast<std::size_t>(i), mine)) too_full = 1;
    }
    // A cell with no particle centre but under a particle's footprint gives its rain to that particle,
    // cells in order (so the sums are the same on every run and every rank count): the particle may be
    // another rank's, which then takes it in the same order.
    std::vector<RainShare> shares;
    std::vector<parallel::Writer> to(static_cast<std::size_t>(ranks()));
    for (std::size_t c = row0; c < row1; ++c) {
      const VolumeCount add = volume.data[c];
      const std::uint32_t i = m_cover_owner[c];
      if (add == 0 || count[c] > 0 || i == k_no_particle) continue;
      if (!is_halo(i)) {
        shares.push_back({c, i, add});
      } else {
        parallel::Writer& w = to[static_cast<std::size_t>(m_halo_rank[i])];
        w.put<std::uint64_t>(c);
        w.put<std::uint32_t>(m_halo_tag[i]);
        w.put<VolumeCount>(add);
      }
    }
    if (ranks() > 1) {
      std::vector<parallel::Bytes> out(to.size());
      for (std::size_t q = 0; q < to.size(); ++q) out[q] = to[q].take();
      for (const parallel::Bytes& msg : m_comm->all_to_all(out)) {
        parallel::Reader rd(msg);
        while (!rd.done()) {
          const auto c = static_cast<std::size_t>(rd.get<std::uint64_t>());
          const auto i = rd.get<std::uint32_t>();
          shares.push_back({c, i, rd.get<VolumeCount>()});
        }
      }
      std::sort(shares.begin(), shares.end(), [](const RainShare& a, const RainShare& b) { return a.cell < b.cell; });
    }
    for (const RainShare& s : shares)
      if (!too_full && !take_rain(s.particle, s.volume)) too_full = 1;
    if (m_comm->any(too_full != 0)) {
      detach_halo();
      invalidate();
      throw NumericalError(particle_cap_message(m_time, m_k.resolution));
    }
    Particles born;
    for (std::size_t c = row0; c < row1; ++c) {
      const VolumeCount add = volume.data[c];
      if (add == 0 || count[c] > 0 || m_cover_owner[c] != k_no_particle) continue;
      const int ix = static_cast<int>(c % static_cast<std::size_t>(m_p.nx));
      const int iy = static_cast<int>(c / static_cast<std::size_t>(m_p.nx));
      born.push((static_cast<float>(ix) + 0.5f) * m_p.cell_dx, (static_cast<float>(iy) + 0.5f) * m_p.cell_dy, add);
    }
    detach_halo();
    invalidate();  // the volumes changed: the maps and the footprints
    add_particles(born);  // own rows only; books the totals (collective)
  }

  [[nodiscard]] core::Grid<float> depth_map() override {
    refresh_maps();
    return m_depth_map;
  }
  [[nodiscard]] core::Grid<float> speed_map() override {
    refresh_maps();
    return m_speed_map;
  }

  /// This rank's particles.
  [[nodiscard]] const Particles& particles() override { return m_s; }
  [[nodiscard]] std::int64_t particle_count() const override { return m_count_all; }
  [[nodiscard]] VolumeTotal held() const override { return m_held_all; }
  [[nodiscard]] VolumeTotal outflow() const override { return m_outflow_all; }
  [[nodiscard]] double time() const override { return m_time; }
  [[nodiscard]] std::int64_t splits() const override { return m_splits_all; }
  [[nodiscard]] std::int64_t merges() const override { return m_merges_all; }
  [[nodiscard]] VolumeCount birth_volume() const override { return m_k.birth_volume; }
  [[nodiscard]] double resolution_m() const override { return m_k.resolution; }

  /// Every rank's particles (gathered in rank order on every rank) and the totals of all of them.
  [[nodiscard]] SolverState save_state() const override {
    SolverState s;
    s.particles = m_s;
    s.ax = m_ax;
    s.ay = m_ay;
    if (ranks() > 1) {
      parallel::Writer w;
      put_particles(w, m_s, m_ax, m_ay);
      const parallel::Bytes all = m_comm->all_gather(w.take());
      s = SolverState{};
      parallel::Reader rd(all);
      while (!rd.done()) get_particles(rd, s.particles, s.ax, s.ay);
    }
    s.outflow = m_outflow_all;
    s.time = m_time;
    s.steps = m_steps;
    s.splits = m_splits_all;
    s.merges = m_merges_all;
    return s;
  }

  /// Takes the particles of this rank's rows from a whole state (saved on any number of ranks).
  void restore_state(const SolverState& s) override {
    invalidate();
    m_s.clear();
    m_ax.clear();
    m_ay.clear();
    for (std::size_t i = 0; i < s.particles.size(); ++i) {
      if (!owns(s.particles.y[i])) continue;
      m_s.push_copy(s.particles, i);
      m_ax.push_back(i < s.ax.size() ? s.ax[i] : 0.0f);
      m_ay.push_back(i < s.ay.size() ? s.ay[i] : 0.0f);
    }
    const bool first = rank() == 0;  // the totals live on rank 0; the others count from 0
    m_outflow = first ? s.outflow : 0;
    m_splits = first ? s.splits : 0;
    m_merges = first ? s.merges : 0;
    m_time = s.time;
    m_steps = s.steps;
    sync_totals(nullptr);
  }

private:
  /// A footprint's rain for a particle: cell, the particle's index on its rank, counts.
  struct RainShare {
    std::size_t cell;
    std::uint32_t particle;
    VolumeCount volume;
  };
  /// Steps between two rebalancings of the strips (the results do not depend on the strips).
  static constexpr std::uint64_t k_rebalance_steps = 64;
  /// A merged pair's area stays under this share of the split's area at the smaller target size: its
  /// target must halve before it splits again.
  static constexpr float k_merged_share_of_split = 0.25f;
  static constexpr int k_splat_bands_per_thread = 8;  ///< the splat's bands of DEM rows per thread (load balance)

  [[nodiscard]] int rank() const { return m_comm->rank(); }
  [[nodiscard]] int ranks() const { return m_comm->size(); }
  [[nodiscard]] int my_first_row() const { return m_strips.first_row[rank()]; }
  [[nodiscard]] int my_end_row() const { return m_strips.first_row[rank() + 1]; }
  [[nodiscard]] int row_of(float y) const { return std::clamp(static_cast<int>(std::floor(y / m_p.cell_dy)), 0, m_p.ny - 1); }
  [[nodiscard]] bool owns(float y) const {
    const int row = row_of(y);
    return row >= my_first_row() && row < my_end_row();
  }
  [[nodiscard]] bool is_halo(std::size_t i) const { return !m_halo_rank.empty() && m_halo_rank[i] >= 0; }

  /// The canonical order of two particles: by y, x, then the rest of their state. Every rank sorts its
  /// particles and its halo by it, so sums over neighbours run in the same order whatever the ranks;
  /// two particles equal in all of it are interchangeable.
  [[nodiscard]] bool comes_first(std::uint32_t a, std::uint32_t b) const {
    auto key = [this](std::uint32_t i) {
      return std::make_tuple(m_s.y[i], m_s.x[i], m_s.volume[i], m_s.u[i], m_s.v[i], m_s.h[i], m_s.d[i], m_ax[i], m_ay[i]);
    };
    return key(a) < key(b);
  }

  [[nodiscard]] float largest_h() const {
    float h_top = 0;
    for (std::size_t i = 0; i < m_s.size(); ++i)
      if (!is_halo(i)) h_top = std::max(h_top, m_s.h[i]);
    return h_top;
  }

  // --- the halo: the other ranks' particles within reach of this rank's rows ----------------------
  /// How far beyond its rows a rank must see for a step to give its particles the one-rank numbers: the
  /// merge's matching (3 partner reaches), the forces' and the depths' pairs (2 cells each), one cell
  /// for the drift.
  [[nodiscard]] float step_halo_width(float cell) const {
    // Adaptive: the partner search reaches half the coarsest size, and the target sizes read the
    // distance to a dry cell, which needs every particle within m_edge_reach.
    const float partner_reach = std::max({cell, m_k.resolution, m_k.adapt.on ? 0.5f * m_k.coarsest : 0.0f});
    return 3.0f * partner_reach + 5.0f * cell + (m_k.adapt.on ? m_edge_reach + 2.0f * cell : 0.0f);
  }
  /// The widest footprint (the disc of V / d), so that a rank sees every particle that covers its cells.
  [[nodiscard]] float cover_halo_width() {
    if (ranks() == 1) return 0;
    float r = 0;
    const physics::ShallowParticlesView p = particles_view();
    for (std::int64_t i = 0; i < p.n; ++i) r = std::max(r, physics::shallow_footprint_radius(p, i));
    return m_comm->max(r) + m_p.cell_dx + m_p.cell_dy;
  }

  /// Calls f on each array of a particle message, in the message's order.
  template <class P, class A, class F>
  static void each_array(P& s, A& ax, A& ay, const F& f) {
    f(s.x), f(s.y), f(s.u), f(s.v), f(s.d), f(s.h), f(s.volume), f(ax), f(ay);
  }
  static void put_particles(parallel::Writer& w, const Particles& s, const std::vector<float>& ax, const std::vector<float>& ay) {
    each_array(s, ax, ay, [&w](const auto& a) { w.put_array(a); });
  }
  static void get_particles(parallel::Reader& rd, Particles& s, std::vector<float>& ax, std::vector<float>& ay) {
    each_array(s, ax, ay, [&rd](auto& a) { rd.get_array_append(a); });
  }
  /// The particles of indices `pick` as a message.
  parallel::Bytes pack(const std::vector<std::uint32_t>& pick, bool with_tags) const {
    Particles s;
    std::vector<float> ax, ay;
    for (std::uint32_t i : pick) {
      s.push_copy(m_s, i);
      ax.push_back(m_ax[i]);
      ay.push_back(m_ay[i]);
    }
    parallel::Writer w;
    put_particles(w, s, ax, ay);
    if (with_tags) w.put_array(pick);
    return w.take();
  }

  /// Appends the other ranks' particles within `width` [m] of this rank's rows, marked as halo (with
  /// their rank and their index there). A single rank has none.
  void attach_halo(float width) {
    if (ranks() == 1) return;
    m_halo_rank.assign(m_s.size(), -1);
    m_halo_tag.assign(m_s.size(), 0);
    const auto n = static_cast<std::uint32_t>(m_s.size());
    std::vector<parallel::Bytes> out(static_cast<std::size_t>(ranks()));
    for (int q = 0; q < ranks(); ++q) {
      if (q == rank()) continue;
      const float y0 = static_cast<float>(m_strips.first_row[q]) * m_p.cell_dy - width;
      const float y1 = static_cast<float>(m_strips.first_row[q + 1]) * m_p.cell_dy + width;
      std::vector<std::uint32_t> pick;
      for (std::uint32_t i = 0; i < n; ++i)
        if (m_s.y[i] >= y0 && m_s.y[i] < y1) pick.push_back(i);
      out[static_cast<std::size_t>(q)] = pack(pick, true);
    }
    const std::vector<parallel::Bytes> in = m_comm->all_to_all(out);
    for (int q = 0; q < ranks(); ++q) {
      if (q == rank()) continue;
      parallel::Reader rd(in[static_cast<std::size_t>(q)]);
      const std::size_t before = m_s.size();
      get_particles(rd, m_s, m_ax, m_ay);
      rd.get_array_append(m_halo_tag);
      m_halo_rank.resize(m_s.size(), q);
      if (m_halo_tag.size() != m_s.size() || before > m_s.size()) throw Error("internal: a halo message from rank " + std::to_string(q) + " is malformed");
    }
    m_area.resize(m_s.size());
  }
  /// Drops the halo, keeping the order of this rank's particles.
  void detach_halo() {
    if (m_halo_rank.empty()) return;
    std::vector<std::uint8_t> gone(m_s.size(), 0);
    bool any = false;
    for (std::size_t i = 0; i < m_s.size(); ++i)
      if (m_halo_rank[i] >= 0) gone[i] = 1, any = true;
    m_halo_rank.clear();
    m_halo_tag.clear();
    if (!any) return;
    m_area.resize(m_s.size());
    compact(gone);
    m_cover_fresh = false;
  }

  /// Sends every particle outside this rank's rows to the rank that owns its row.
  void migrate() {
    if (ranks() == 1) return;
    std::vector<std::vector<std::uint32_t>> leaving(static_cast<std::size_t>(ranks()));
    std::vector<std::uint8_t> gone(m_s.size(), 0);
    for (std::size_t i = 0; i < m_s.size(); ++i) {
      const int q = m_strips.owner(row_of(m_s.y[i]));
      if (q == rank()) continue;
      leaving[static_cast<std::size_t>(q)].push_back(static_cast<std::uint32_t>(i));
      gone[i] = 1;
    }
    std::vector<parallel::Bytes> out(leaving.size());
    for (std::size_t q = 0; q < leaving.size(); ++q) out[q] = pack(leaving[q], false);
    const std::vector<parallel::Bytes> in = m_comm->all_to_all(out);
    m_area.resize(m_s.size());
    compact(gone);
    for (const parallel::Bytes& msg : in) {
      parallel::Reader rd(msg);
      get_particles(rd, m_s, m_ax, m_ay);
    }
    m_area.resize(m_s.size());
  }

  /// New strips with about the same particles (and a share for the cells, whose maps and rain each rank
  /// does) on every rank. The same on every rank: the counts per row are summed over all of them.
  void rebalance() {
    std::vector<std::int64_t> per_row(static_cast<std::size_t>(m_p.ny), 0);
    for (float y : m_s.y) ++per_row[static_cast<std::size_t>(row_of(y))];
    m_comm->sum(per_row);
    std::vector<double> weight(per_row.size());
    for (std::size_t r = 0; r < weight.size(); ++r) weight[r] = static_cast<double>(per_row[r]) + 0.05 * m_valid_in_row[r];
    m_strips = Strips::balanced(weight, ranks());
    migrate();
  }

  /// The totals over every rank after a collective change (a step, new water, a restore).
  void sync_totals(StepReport* r) {
    m_held = m_s.total_volume();
    std::vector<VolumeTotal> vol{m_held, m_outflow};
    std::vector<std::int64_t> counts{static_cast<std::int64_t>(m_s.size()), m_splits, m_merges, r ? r->left : 0, r ? r->splits : 0,
                                     r ? r->merges : 0};
    if (ranks() > 1) {
      m_comm->sum(vol);
      m_comm->sum(counts);
    }
    m_held_all = vol[0];
    m_outflow_all = vol[1];
    m_count_all = counts[0];
    m_splits_all = counts[1];
    m_merges_all = counts[2];
    if (r && ranks() > 1) {
      r->left = counts[3];
      r->splits = static_cast<int>(counts[4]);
      r->merges = static_cast<int>(counts[5]);
      r->max_speed = m_comm->max(r->max_speed);
      r->max_depth = m_comm->max(r->max_depth);
    }
  }

  // --- views for the shared passes (physics/shallow_passes.hpp) -------------------------------------
  [[nodiscard]] physics::ShallowTerrainView terrain_view() const {
    return {m_bed.data.data(), m_valid.data.data(), m_near_nodata_wall.data.data(), m_manning.empty() ? nullptr : m_manning.data(),
            m_p.nx, m_p.ny, m_p.cell_dx, m_p.cell_dy, m_p.edges_open, m_p.nodata_open};
  }
  [[nodiscard]] physics::ShallowParticlesView particles_view() {
    return {m_s.x.data(), m_s.y.data(), m_s.u.data(), m_s.v.data(), m_s.d.data(), m_s.h.data(), m_area.data(),
            m_ax.data(), m_ay.data(), m_s.volume.data(), static_cast<std::int64_t>(m_s.size())};
  }
  [[nodiscard]] physics::ShallowNeighbours neighbours() const {
    return {m_start.data(), m_cell_h.empty() ? nullptr : m_cell_h.data(), m_nb_size, m_nbx, m_nby, m_k.width, m_k.height,
            m_reach_h.empty() ? nullptr : m_reach_h.data()};
  }
  [[nodiscard]] physics::ShallowPassParams pass_params() const {
    // h_hi: without adaptivity h stays within the neighbour cell (as before it was a choice); adaptive
    // sizes reach the coarsest h, over several cells.
    return {m_k.lattice_norm, m_k.separating_share, m_k.adapt.on ? m_k.h_max : m_nb_size, m_h_top};
  }
  [[nodiscard]] std::size_t dem_cell(float x, float y) const { return static_cast<std::size_t>(terrain_view().cell_of(x, y)); }

  // --- 1. sort ------------------------------------------------------------------------------------
  /// Sorts the particles (and the halo) by neighbour cell, and within a cell in the canonical order.
  void sort_and_bin(const NeighbourCells& cells_now) {
    m_cover_fresh = false;  // the owners are particle indices, which the sort permutes
    m_reach_h.clear();      // of the last binning
    m_nb_size = cells_now.size;
    m_nbx = cells_now.nx;
    m_nby = cells_now.ny;
    const std::size_t n = m_s.size();
    const std::size_t cells = static_cast<std::size_t>(m_nbx) * static_cast<std::size_t>(m_nby);
    m_start.assign(cells + 1, 0);
    m_key.resize(n);
    m_ax.resize(n, 0.0f);
    m_ay.resize(n, 0.0f);
    const physics::ShallowNeighbours grid = neighbours();
    for (std::size_t i = 0; i < n; ++i) {
      m_key[i] = grid.cell_of(m_s.x[i], m_s.y[i]);
      ++m_start[m_key[i] + 1];
    }
    std::partial_sum(m_start.begin(), m_start.end(), m_start.begin());
    std::vector<std::uint32_t> fill(m_start.begin(), m_start.end() - 1);
    m_order.resize(n);
    for (std::size_t i = 0; i < n; ++i) m_order[fill[m_key[i]]++] = static_cast<std::uint32_t>(i);
    const auto cell_count = static_cast<std::int64_t>(cells);
#pragma omp parallel for schedule(dynamic, 1024)
    for (std::int64_t c = 0; c < cell_count; ++c)
      if (m_start[c + 1] - m_start[c] > 1)
        std::sort(m_order.begin() + m_start[c], m_order.begin() + m_start[c + 1],
                  [this](std::uint32_t a, std::uint32_t b) { return comes_first(a, b); });
    permute(m_s.x);
    permute(m_s.y);
    permute(m_s.u);
    permute(m_s.v);
    permute(m_s.d);
    permute(m_s.h);
    permute(m_s.volume);
    permute(m_ax);
    permute(m_ay);
    if (!m_halo_rank.empty()) {
      permute(m_halo_rank);
      permute(m_halo_tag);
    }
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
  // --- 2. depth, 3. forces (for the halo too: its particles near this rank's rows come out as their
  // own rank computes them, and the merge reads them) ---------------------------------------------
  void depth_pass() {
    const auto n = static_cast<std::int64_t>(m_s.size());
    const physics::ShallowParticlesView p = particles_view();
    const physics::ShallowTerrainView t = terrain_view();
    physics::ShallowPassParams pp = pass_params();  // h_hi: pass_params says
    if (m_k.adapt.on) {
      // The neighbours' h of the last step, and how far they reach, for the pairs' larger kernels.
      m_h_before = m_s.h;
      pp.neighbour_h = m_h_before.data();
      refresh_cell_h();
    }
    const physics::ShallowNeighbours nb = neighbours();
    if (m_passes) {
      m_passes->depth(p, nb, pp);
    } else {
#pragma omp parallel for schedule(dynamic, 256)
      for (std::int64_t i = 0; i < n; ++i) physics::shallow_depth(p, nb, t, m_p, pp, i);
    }
    m_h_top = m_comm->max(largest_h());
    refresh_cell_h();
  }
  /// The largest h in each neighbour cell: a pair (i, j) interacts within 2 max(h_i, h_j), so the force
  /// pass skips the cells too far for any of their particles; and, adaptive, refresh_reach_h.
  void refresh_cell_h() {
    m_cell_h.assign(static_cast<std::size_t>(m_nbx) * m_nby, 0.0f);
    for (std::size_t c = 0; c + 1 < m_start.size(); ++c)
      for (std::uint32_t j = m_start[c]; j < m_start[c + 1]; ++j) m_cell_h[c] = std::max(m_cell_h[c], m_s.h[j]);
    if (m_k.adapt.on) refresh_reach_h();
  }

  /// Per neighbour cell, the largest h of the particles whose support may reach into it: a particle's
  /// force sums search that far (2 max(h_i, it)) instead of twice the largest h of all, so that fine
  /// particles next to coarse ones search a few cells, not the coarse ones' reach. Exact: a pair (i, j)
  /// interacts within 2 max(h_i, h_j), and j's cell marks every cell within 2 h_j of it.
  void refresh_reach_h() {
    m_reach_h.assign(m_cell_h.size(), 0.0f);
    for (int cy = 0; cy < m_nby; ++cy)
      for (int cx = 0; cx < m_nbx; ++cx) {
        const float hc = m_cell_h[static_cast<std::size_t>(cy) * m_nbx + cx];
        if (!(hc > 0)) continue;
        const int k = static_cast<int>(std::ceil(2.0f * hc / m_nb_size));
        for (int oy = std::max(0, cy - k); oy <= std::min(m_nby - 1, cy + k); ++oy)
          for (int ox = std::max(0, cx - k); ox <= std::min(m_nbx - 1, cx + k); ++ox) {
            float& r = m_reach_h[static_cast<std::size_t>(oy) * m_nbx + ox];
            r = std::max(r, hc);
          }
      }
  }

  void force_pass() {
    const auto n = static_cast<std::int64_t>(m_s.size());
    const physics::ShallowParticlesView p = particles_view();
    const physics::ShallowNeighbours nb = neighbours();
    const physics::ShallowTerrainView t = terrain_view();
    physics::ShallowPassParams pp = pass_params();
    if (m_k.adapt.on) pp.neighbour_h = m_s.h.data();  // the pairs' larger kernels (the force pass reads the new h)
    if (m_passes) {
      m_passes->force(p, nb, pp);
      return;
    }
#pragma omp parallel for schedule(dynamic, 256)
    for (std::int64_t i = 0; i < n; ++i) physics::shallow_force(p, nb, t, m_p, pp, i);
  }

  // --- 4. integrate -------------------------------------------------------------------------------
  /// Kick and drift of every particle; this rank books the outflow of its own.
  void integrate(float dt, StepReport& r) {
    const auto n = static_cast<std::int64_t>(m_s.size());
    m_leaving.assign(static_cast<std::size_t>(n), 0);
    float vmax = 0, dmax = 0;
    bool bad = false;
    const physics::ShallowParticlesView p = particles_view();
    const physics::ShallowTerrainView t = terrain_view();
    m_not_finite.resize(static_cast<std::size_t>(n));  // every flag is written below
    if (m_passes) m_passes->kick_drift(p, dt, m_leaving.data(), m_not_finite.data());
#pragma omp parallel for schedule(static) reduction(max : vmax, dmax) reduction(|| : bad)
    for (std::int64_t i = 0; i < n; ++i) {
      if (!m_passes) physics::shallow_kick_drift_flags(p, t, m_p, dt, i, m_leaving.data(), m_not_finite.data());
      if (is_halo(static_cast<std::size_t>(i))) continue;
      if (m_not_finite[i]) bad = true;
      vmax = std::max(vmax, std::sqrt(m_s.u[i] * m_s.u[i] + m_s.v[i] * m_s.v[i]));
      dmax = std::max(dmax, m_s.d[i]);
    }
    if (m_comm->any(bad)) throw NumericalError(non_finite_message(m_time, dt));
    r.max_speed = vmax;
    r.max_depth = dmax;
    std::int64_t left = 0;
    for (std::int64_t i = 0; i < n; ++i)
      if (m_leaving[i] && !is_halo(static_cast<std::size_t>(i))) {
        m_outflow += m_s.volume[i];
        ++left;
      }
    r.left = left;  // merge_drop_and_split removes them, after its search on this step's neighbour grid
  }

  /// Resizes every particle array to n.
  void resize_particles(std::size_t n) {
    for (auto* a : {&m_s.x, &m_s.y, &m_s.u, &m_s.v, &m_s.d, &m_s.h, &m_area, &m_ax, &m_ay}) a->resize(n);
    m_s.volume.resize(n);
  }

  /// Drops the particles marked in `gone`, keeping the order of the rest (the halo's marks with them).
  void compact(const std::vector<std::uint8_t>& gone) {
    const physics::ShallowParticlesView p = particles_view();
    const bool halo = !m_halo_rank.empty();
    std::int64_t k = 0;
    for (std::int64_t i = 0; i < p.n; ++i) {
      if (gone[static_cast<std::size_t>(i)]) continue;
      if (k != i) {
        physics::shallow_copy_particle(p, i, p, k);
        if (halo) m_halo_rank[k] = m_halo_rank[i], m_halo_tag[k] = m_halo_tag[i];
      }
      ++k;
    }
    resize_particles(static_cast<std::size_t>(k));
    if (halo) m_halo_rank.resize(static_cast<std::size_t>(k)), m_halo_tag.resize(static_cast<std::size_t>(k));
  }

  // --- 5. merge, drop the halo, split -------------------------------------------------------------
  /// Merging is a matching, as on the GPU: a crowded particle claims its nearest neighbour (the first in
  /// the sorted order wins a claim), and absorbs it when nobody claims the claimer in turn (or the claim
  /// is mutual and it comes first). Every decision reads only particles within three partner reaches,
  /// so a rank decides its own pairs, and those across its rows' edges, as one rank would.
  void merge_drop_and_split(StepReport& r) {
    const float res2 = m_k.resolution * m_k.resolution;
    const float a_max = static_cast<float>(m_config.split_area) * res2;
    const float a_min = static_cast<float>(m_config.merge_area) * res2;
    const std::size_t n = m_s.size();
    const auto ni = static_cast<std::int64_t>(n);
    const physics::ShallowTerrainView t = terrain_view();
    const physics::ShallowParticlesView p = particles_view();  // no array changes size while merging
    const physics::ShallowNeighbours nb = neighbours();
    m_partner.assign(n, k_no_particle);
    m_claim.assign(n, k_no_particle);
    const bool adaptive = m_k.adapt.on;
    if (adaptive) refresh_targets();
    // Adaptive: a particle is crowded below merge_area x its target size^2, and merges only with a
    // partner that keeps the pair under k_merged_share_of_split of the split's area at the smaller target
    // (the hysteresis).
    const float merged_area_max = k_merged_share_of_split * static_cast<float>(m_config.split_area);
    const float merge_share = static_cast<float>(m_config.merge_area);
#pragma omp parallel for schedule(dynamic, 256)
    for (std::int64_t i = 0; i < ni; ++i) {
      if (m_leaving[i]) continue;
      if (!adaptive) {
        if (m_area[i] < a_min) m_partner[i] = physics::shallow_merge_partner(p, nb, m_leaving.data(), m_k.resolution, i);
      } else if (m_area[i] < merge_share * m_target[i] * m_target[i]) {
        m_partner[i] = physics::shallow_merge_partner(p, nb, m_leaving.data(), m_k.resolution, i, m_target.data(), merged_area_max,
                                                      merge_share);
      }
    }
    for (std::size_t i = 0; i < n; ++i)
      if (m_partner[i] != k_no_particle) m_claim[m_partner[i]] = std::min(m_claim[m_partner[i]], static_cast<std::uint32_t>(i));
    // The absorber i is written and its partner j only read: a claimed particle absorbs nobody.
    std::vector<std::uint8_t> merged(n, 0);
    int merges = 0;
#pragma omp parallel for schedule(static) reduction(+ : merges)
    for (std::int64_t i = 0; i < ni; ++i) {
      const std::uint32_t j = m_partner[i];
      if (j == k_no_particle || m_claim[j] != static_cast<std::uint32_t>(i)) continue;
      const std::uint32_t mine = m_claim[i];
      if (mine != k_no_particle && !(mine == j && static_cast<std::uint32_t>(i) < j)) continue;
      if (!physics::shallow_merge_into(p, t, i, j, adaptive)) continue;
      merged[j] = 1;
      if (!is_halo(static_cast<std::size_t>(i))) ++merges;
    }
    // The halo, the merged and the departed go.
    std::vector<std::uint8_t>& gone = m_leaving;
    for (std::size_t i = 0; i < n; ++i) gone[i] = gone[i] || merged[i] || is_halo(i);
    if (adaptive) {  // the targets follow their particles through the compaction
      std::size_t k = 0;
      for (std::size_t i = 0; i < n; ++i)
        if (!gone[i]) m_split_target[k++] = m_split_target[i];
      m_split_target.resize(k);
    }
    compact(gone);
    m_halo_rank.clear();
    m_halo_tag.clear();
    // Split: a particle spread thinner than a_max over the ground, with volume enough for seven births;
    // the children go to the end, in the order of their parents.
    const std::size_t m = m_s.size();
    std::vector<std::uint32_t> splitting;
    const physics::ShallowParticlesView kept = particles_view();
    const float split_share = static_cast<float>(m_config.split_area);
    for (std::size_t i = 0; i < m; ++i) {
      const float a_split = adaptive ? split_share * m_split_target[i] * m_split_target[i] : a_max;
      if (physics::shallow_wants_split(kept, t, a_split, 7 * m_k.birth_volume, static_cast<std::int64_t>(i)))
        splitting.push_back(static_cast<std::uint32_t>(i));
    }
    const int splits = static_cast<int>(splitting.size());
    if (splits) {
      resize_particles(m + 6 * splitting.size());
      const physics::ShallowParticlesView grown = particles_view();
      for (std::size_t k = 0; k < splitting.size(); ++k) physics::shallow_split(grown, splitting[k], static_cast<std::int64_t>(m + 6 * k));
    }
    m_splits += splits;
    m_merges += merges;
    r.splits = splits;
    r.merges = merges;
  }

  // --- adaptive resolution -------------------------------------------------------------------------
  /// The static grids of the target sizes: each DEM cell's bed slope and its distance to the nearest
  /// nodata cell or domain edge (capped at m_edge_reach).
  void set_up_adaptive_grids() {
    m_edge_reach = m_k.adapt.edge_ratio * m_k.coarsest + std::max(m_p.cell_dx, m_p.cell_dy);
    const int nx = m_p.nx, ny = m_p.ny;
    const float dx = m_p.cell_dx, dy = m_p.cell_dy;
    m_slope.assign(static_cast<std::size_t>(nx) * ny, 0.0f);
    auto bed = [&](int ix, int iy, int jx, int jy) {  // the bed at (jx, jy), or at (ix, iy) if that is outside or nodata
      if (jx < 0 || jy < 0 || jx >= nx || jy >= ny || !m_valid.at(jx, jy)) return m_bed.at(ix, iy);
      return m_bed.at(jx, jy);
    };
    std::vector<std::int64_t> valid_cells;
    for (int iy = 0; iy < ny; ++iy)
      for (int ix = 0; ix < nx; ++ix) {
        if (!m_valid.at(ix, iy)) continue;
        valid_cells.push_back(static_cast<std::int64_t>(iy) * nx + ix);
        const float gx = (bed(ix, iy, ix + 1, iy) - bed(ix, iy, ix - 1, iy)) / (2.0f * dx);
        const float gy = (bed(ix, iy, ix, iy + 1) - bed(ix, iy, ix, iy - 1)) / (2.0f * dy);
        m_slope[static_cast<std::size_t>(iy) * nx + ix] = std::sqrt(gx * gx + gy * gy);
      }
    m_wall_distance.assign(static_cast<std::size_t>(nx) * ny, m_edge_reach);
    graded_minimum(nx, ny, dx, dy, valid_cells, [this](int ix, int iy) { return m_valid.at(ix, iy) != 0; }, 1.0f, 0.0f, m_wall_distance);
  }

  /// Each particle's target size (the merge's) and its split size (the flow's criteria alone, ungraded:
  /// ground and neighbours keep a particle from merging but do not split it).
  /// The target: physics::shallow_target_size from its depth, its speed, the bed's slope
  /// under it and its distance to a nodata cell or the domain's edge, then graded over the neighbour
  /// grid, so that sizes grow by at most 1 / edge_ratio of the distance: a neighbour cell's size is at
  /// most the smallest target of its particles, and at most the finest size (an empty cell: dry ground)
  /// plus 1 / edge_ratio of the distance to any other cell's. So a shore, a front or a single fast
  /// particle keeps the sizes around it fine, and neighbours never differ by much (the pressure pairs of
  /// very unequal particles are not balanced). The grid is the step's: the result is the state's, on any
  /// rank count.
  void refresh_targets() {
    const std::size_t cells = static_cast<std::size_t>(m_nbx) * static_cast<std::size_t>(m_nby);
    const auto n = static_cast<std::int64_t>(m_s.size());
    m_target.resize(m_s.size());
    m_split_target.resize(m_s.size());
    const float g = m_p.gravity;
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < n; ++i) {
      const std::size_t dem = dem_cell(m_s.x[i], m_s.y[i]);
      const float speed = std::sqrt(m_s.u[i] * m_s.u[i] + m_s.v[i] * m_s.v[i]);
      // From the wall itself: the distance between cell centres plus half a cell.
      const float wall = m_wall_distance[dem] + 0.5f * std::min(m_p.cell_dx, m_p.cell_dy);
      m_target[i] = physics::shallow_target_size(m_k.adapt, m_s.d[i], speed, g, m_slope[dem], wall);
      m_split_target[i] = physics::shallow_target_size(m_k.adapt, m_s.d[i], speed, g, m_slope[dem], wall, true);
    }
    m_nb_size_field.assign(cells, m_k.coarsest);
    m_nb_held.assign(cells, 0);
    std::vector<std::int64_t> held;
    const physics::ShallowNeighbours nb = neighbours();
    for (std::int64_t i = 0; i < n; ++i) {
      if (m_leaving[i]) continue;
      const std::uint32_t c = nb.cell_of(m_s.x[i], m_s.y[i]);
      if (!m_nb_held[c]) held.push_back(c);
      m_nb_held[c] = 1;
      m_nb_size_field[c] = std::min(m_nb_size_field[c], m_target[i]);
    }
    graded_minimum(m_nbx, m_nby, m_nb_size, m_nb_size, held,
                   [this](int cx, int cy) { return m_nb_held[static_cast<std::size_t>(cy) * m_nbx + cx] != 0; },
                   1.0f / m_k.adapt.edge_ratio, m_k.resolution, m_nb_size_field);
    const float within_cell = 0.5f * m_nb_size / m_k.adapt.edge_ratio;
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < n; ++i)
      m_target[i] = std::min(m_target[i], m_nb_size_field[nb.cell_of(m_s.x[i], m_s.y[i])] + within_cell);
  }

  // --- maps -----------------------------------------------------------------------------------------
  void invalidate() {
    m_maps_fresh = false;
    m_cover_fresh = false;
  }
  /// Each valid DEM cell of this rank's rows whose centre lies within a particle's footprint (the disc
  /// of its area V / d around it) and whose bed lies below that particle's surface: the nearest such
  /// particle (the first in the canonical order on a tie), else k_no_particle. The particles of the
  /// halo take part.
  void refresh_cover() {
    if (m_cover_fresh) return;
    const std::size_t cells = static_cast<std::size_t>(m_p.nx) * static_cast<std::size_t>(m_p.ny);
    m_cover_owner.assign(cells, k_no_particle);
    std::vector<float> best(cells, std::numeric_limits<float>::infinity());
    refresh_surfaces();
    const std::int64_t row0 = static_cast<std::int64_t>(my_first_row()) * m_p.nx, row1 = static_cast<std::int64_t>(my_end_row()) * m_p.nx;
    const physics::ShallowParticlesView p = particles_view();
    const physics::ShallowTerrainView t = terrain_view();
    for (std::size_t i = 0; i < m_s.size(); ++i)
      physics::for_footprint_cells(p, t, m_eta[i], static_cast<std::int64_t>(i), [&](std::int64_t c, float r2) {
        if (c < row0 || c >= row1) return;
        if (r2 < best[c] || (r2 == best[c] && comes_first(static_cast<std::uint32_t>(i), m_cover_owner[c]))) {
          best[c] = r2;
          m_cover_owner[c] = static_cast<std::uint32_t>(i);
        }
      });
    m_cover_fresh = true;
  }

  /// Adaptive: the depth and speed maps (shallow/surface_map.hpp): each particle's water surface, less the bed, on
  /// the cells its kernel covers and its water can reach, scaled so that the volume under the map is the
  /// particles' (to rounding). Drawn once per state of the particles (a step, new water or a restore
  /// invalidates them), in the canonical order of the neighbour grid; over ranks every rank draws the
  /// whole map from every rank's particles, so each holds what one rank would.
  void refresh_maps() {
    if (m_maps_fresh) return;
    m_maps_fresh = true;
    if (!m_k.adapt.on) {
      refresh_splat_maps();
      return;
    }
    if (m_depth_map.nx != m_p.nx || m_depth_map.ny != m_p.ny) {
      m_depth_map = core::Grid<float>(m_p.nx, m_p.ny, 0.0f);
      m_speed_map = core::Grid<float>(m_p.nx, m_p.ny, 0.0f);
    }
    const NeighbourCells cells_now = neighbour_cells_for(m_comm->max(largest_h()), m_k);
    if (ranks() == 1) {
      draw_maps(cells_now);
      return;
    }
    SolverState all = save_state();  // every rank's particles, on every rank (collective)
    std::swap(m_s, all.particles);
    std::swap(m_ax, all.ax);
    std::swap(m_ay, all.ay);
    draw_maps(cells_now);
    std::swap(m_s, all.particles);  // this rank's again, as they were
    std::swap(m_ax, all.ax);
    std::swap(m_ay, all.ay);
    m_area.resize(m_s.size());
  }
  void draw_maps(const NeighbourCells& cells_now) {
    sort_and_bin(cells_now);
    refresh_surfaces();
    m_surface_map.draw(particles_view(), terrain_view(), m_eta.data(), m_k.splat_h, m_k.cell_area, m_depth_map, m_speed_map);
  }
  /// Each particle's volume spread over the valid cells within 2 h of it whose bed lies below its
  /// surface (so a pond's water stays off its banks), by W normalised to 1: the volume under the map is
  /// the particles' (to rounding). A particle whose kernel meets no such cell centre keeps its volume in
  /// its own cell. Scattered in bands of DEM rows, each cell's terms in the particles' sorted order, so
  /// deterministic on any thread count. speed: the volume-weighted |u| instead.
  /// Both maps in one pass; each rank draws its rows, with its halo, and every rank gets the whole maps.
  /// Without adaptivity (the CUDA backend draws the same).
  void refresh_splat_maps() {
    m_depth_map = core::Grid<float>(m_p.nx, m_p.ny, 0.0f);
    m_speed_map = core::Grid<float>(m_p.nx, m_p.ny, 0.0f);
    if (m_count_all == 0) return;
    const float h_all = m_comm->max(largest_h());
    const float splat_top = std::max(h_all, m_k.splat_h);  // the largest splat_h over every rank
    const NeighbourCells cells_now = neighbour_cells_for(h_all, m_k);
    attach_halo(2.0f * splat_top + cells_now.size);
    const std::size_t n = m_s.size();
    sort_and_bin(cells_now);  // the maps follow the particles as they are now
    refresh_surfaces();
    std::vector<float> norm(n, 0.0f);
    const physics::ShallowParticlesView p = particles_view();
    const physics::ShallowTerrainView t = terrain_view();
    const auto ni = static_cast<std::int64_t>(n);
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < ni; ++i) norm[i] = physics::shallow_splat_norm(p, t, m_eta[i], splat_h(i), i);
    // The splat scattered: the DEM's rows in bands, and each band adds, in the sorted order, the
    // particles whose support reaches it, so that every cell gets the gather's terms
    // (physics::shallow_splat_cell) in the gather's order whatever the thread count. A particle visits
    // only the cells of its own support, and a band only the box its particles reach: the draw costs
    // the wet cells, not the DEM.
    const int row0 = my_first_row(), row1 = my_end_row();
    const int bands = std::max(1, std::min(row1 - row0, k_splat_bands_per_thread * omp_get_max_threads()));
    const float reach = 2.0f * splat_top + std::max(m_p.cell_dx, m_p.cell_dy);
#pragma omp parallel for schedule(dynamic, 1)
    for (int b = 0; b < bands; ++b) {
      const int band0 = row0 + static_cast<int>(static_cast<std::int64_t>(row1 - row0) * b / bands);
      const int band1 = row0 + static_cast<int>(static_cast<std::int64_t>(row1 - row0) * (b + 1) / bands);
      // The neighbour rows whose particles may reach the band (particles are sorted by neighbour cell, row-major).
      const int by0 = std::clamp(static_cast<int>(std::floor((static_cast<float>(band0) * m_p.cell_dy - reach) / m_nb_size)), 0, m_nby - 1);
      const int by1 = std::clamp(static_cast<int>(std::floor((static_cast<float>(band1) * m_p.cell_dy + reach) / m_nb_size)), 0, m_nby - 1);
      const std::uint32_t j0 = m_start[static_cast<std::size_t>(by0) * m_nbx], j1 = m_start[static_cast<std::size_t>(by1 + 1) * m_nbx];
      if (j0 == j1) continue;
      float x_lo = std::numeric_limits<float>::infinity(), x_hi = -x_lo;
      for (std::uint32_t j = j0; j < j1; ++j) x_lo = std::min(x_lo, m_s.x[j]), x_hi = std::max(x_hi, m_s.x[j]);
      const int col0 = std::clamp(static_cast<int>(std::floor((x_lo - reach) / m_p.cell_dx)), 0, m_p.nx - 1);
      const int col1 = std::clamp(static_cast<int>(std::floor((x_hi + reach) / m_p.cell_dx)), 0, m_p.nx - 1);
      const std::size_t width = static_cast<std::size_t>(col1 - col0 + 1);
      std::vector<double> vol(static_cast<std::size_t>(band1 - band0) * width, 0.0), mom(vol.size(), 0.0);
      auto at = [&](std::int64_t c) {
        return static_cast<std::size_t>(c / m_p.nx - band0) * width + static_cast<std::size_t>(c % m_p.nx - col0);
      };
      for (std::uint32_t j = j0; j < j1; ++j) {
        const double speed = physics::shallow_splat_speed(p, j);
        physics::shallow_splat_scatter(p, t, m_eta.data(), norm.data(), m_k.splat_h, j, band0, band1, [&](std::int64_t c, double w) {
          vol[at(c)] += w;
          mom[at(c)] += w * speed;
        });
      }
      for (int iy = band0; iy < band1; ++iy)
        for (int ix = col0; ix <= col1; ++ix) {
          const std::int64_t c = static_cast<std::int64_t>(iy) * m_p.nx + ix;
          const std::size_t k = at(c);
          if (!m_valid.data[c] || !(vol[k] > 0)) continue;
          m_speed_map.data[c] = static_cast<float>(mom[k] / vol[k]);
          m_depth_map.data[c] = static_cast<float>(vol[k] / m_k.cell_area);
        }
    }
    detach_halo();
    if (ranks() > 1) {
      gather_rows(m_depth_map);
      gather_rows(m_speed_map);
    }
  }
  /// Every rank's rows of a map, on every rank.
  void gather_rows(core::Grid<float>& map) {
    const auto begin = map.data.begin() + static_cast<std::ptrdiff_t>(my_first_row()) * m_p.nx;
    const auto end = map.data.begin() + static_cast<std::ptrdiff_t>(my_end_row()) * m_p.nx;
    const std::vector<float> mine(begin, end);
    parallel::Writer w;
    w.put_array(mine);
    const parallel::Bytes all = m_comm->all_gather(w.take());
    parallel::Reader rd(all);
    std::vector<float> rows;
    while (!rd.done()) rd.get_array_append(rows);
    if (rows.size() != map.data.size()) throw Error("internal: the ranks' rows of a map do not add up to the DEM");
    map.data = std::move(rows);
  }
  /// The splat's smoothing length of particle i [m]: its own h, at least the DEM cell's reach.
  [[nodiscard]] float splat_h(std::int64_t i) const { return std::max(m_s.h[i], m_k.splat_h); }
  /// The surfaces eta = d + b of the particles where they are now (after a step's drift). Adaptive: the
  /// depth by summation is the water seen through the particle's kernel, so a particle wider than the
  /// DEM's cells adds the bed seen through the same kernel (a flat lake gives a flat surface over any bed);
  /// a narrower one, and every particle without adaptivity, the bilinear bed at its centre.
  void refresh_surfaces() {
    m_eta.resize(m_s.size());
    const auto n = static_cast<std::int64_t>(m_s.size());
    const physics::ShallowTerrainView t = terrain_view();
    const float wide = m_k.adapt.on ? 1.5f * std::max(m_p.cell_dx, m_p.cell_dy) : std::numeric_limits<float>::infinity();
#pragma omp parallel for schedule(dynamic, 256)
    for (std::int64_t i = 0; i < n; ++i)
      m_eta[i] = m_s.d[i] + (m_s.h[i] > wide ? physics::smoothed_bed_sampled(t, m_s.x[i], m_s.y[i], m_s.h[i]) : t.bed_at(m_s.x[i], m_s.y[i]));
  }

  core::Grid<std::uint8_t> m_valid;
  core::Grid<float> m_bed;  ///< [m] elevations, nodata filled (sph::bed_elevations at datum 0)
  std::vector<float> m_manning;
  ShallowConfig m_config;
  const SolverConstants m_k;
  const physics::ShallowParams m_p;  ///< m_k.params
  std::shared_ptr<parallel::Comm> m_comm;
  Strips m_strips;
  std::unique_ptr<ParticlePasses> m_passes;  ///< passes 2 to 4 elsewhere (a GPU), or null: this rank's threads
  std::vector<int> m_valid_in_row;  ///< valid DEM cells per row (the strips' balance)

  Particles m_s;  ///< this rank's particles, and while a pass needs it, the halo after them or among them
  std::vector<float> m_area, m_eta, m_ax, m_ay;
  std::vector<int> m_halo_rank;            ///< per particle: -1 = this rank's, else the rank it is a copy of
  std::vector<std::uint32_t> m_halo_tag;   ///< per halo particle: its index on that rank
  std::vector<std::uint8_t> m_leaving, m_not_finite;
  std::vector<std::uint32_t> m_partner, m_claim;
  std::vector<std::uint32_t> m_start, m_key, m_order;
  std::vector<unsigned char> m_tmp_bytes;
  core::Grid<float> m_depth_map, m_speed_map;
  bool m_maps_fresh = false;  ///< the maps belong to the particles as they are
  bool m_cover_fresh = false;  ///< m_cover_owner belongs to the particles as they are
  std::vector<std::uint32_t> m_cover_owner;  ///< per DEM cell: the particle whose footprint takes its rain, or k_no_particle
  float m_nb_size = 1;
  float m_h_top = 1;  ///< the largest h of the last depth pass [m], over every rank
  std::vector<float> m_cell_h;  ///< the largest h per neighbour cell [m]
  core::Grid<std::uint8_t> m_near_nodata_wall;  ///< cells within reach of a closed nodata cell
  // Adaptive resolution (refresh_targets).
  std::vector<float> m_target;         ///< per particle: its target size [m] (every criterion, graded): the merge's
  std::vector<float> m_split_target;   ///< per particle: the flow's criteria alone: the split's (after the merge, compacted)
  std::vector<float> m_slope;          ///< per DEM cell: the bed's slope (rise over run)
  std::vector<float> m_wall_distance;  ///< per DEM cell: distance to the nearest nodata cell or domain edge [m]
  std::vector<std::uint8_t> m_nb_held;    ///< per neighbour cell: holds a particle
  std::vector<float> m_nb_size_field;     ///< per neighbour cell: the graded target size [m]
  std::vector<float> m_reach_h;        ///< per neighbour cell: refresh_reach_h
  std::vector<float> m_h_before;       ///< the particles' h before the depth pass (its neighbours read them)
  float m_edge_reach = 0;              ///< [m] beyond this distance an edge no longer limits a size
  SurfaceMap m_surface_map;
  int m_nbx = 1, m_nby = 1;

  // This rank's share, and the totals over every rank (kept by sync_totals).
  VolumeTotal m_held = 0, m_outflow = 0;
  std::int64_t m_splits = 0, m_merges = 0;
  VolumeTotal m_held_all = 0, m_outflow_all = 0;
  std::int64_t m_count_all = 0, m_splits_all = 0, m_merges_all = 0;
  double m_time = 0;
  std::uint64_t m_steps = 0;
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

void Particles::push_copy(const Particles& from, std::size_t i) {
  push(from.x[i], from.y[i], from.volume[i], from.u[i], from.v[i]);
  d.back() = from.d[i];
  h.back() = from.h[i];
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

std::unique_ptr<Solver> make_cpu_solver(const terrain::Terrain& terrain, const ShallowConfig& config, std::shared_ptr<parallel::Comm> comm,
                                        std::unique_ptr<ParticlePasses> passes) {
  validate(config);
  return std::make_unique<CpuSolver>(terrain, config, std::move(comm), std::move(passes));
}

}  // namespace rainflood::shallow
