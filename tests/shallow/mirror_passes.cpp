#include "shallow/mirror_passes.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "shallow/shallow_scenes.hpp"

namespace rainflood::test_support {

namespace {

using physics::VolumeCount;

class MirrorPasses final : public shallow::ParticlePasses {
public:
  [[nodiscard]] std::string name() const override { return "mirror passes (host copies)"; }

  void bind(const physics::ShallowTerrainView& t, const physics::ShallowParams& prm) override {
    const auto cells = static_cast<std::size_t>(t.nx) * static_cast<std::size_t>(t.ny);
    m_bed.assign(t.bed, t.bed + cells);
    m_valid.assign(t.valid, t.valid + cells);
    m_near.assign(t.near_nodata_wall, t.near_nodata_wall + cells);
    if (t.manning) m_manning.assign(t.manning, t.manning + cells);
    m_t = t;
    m_t.bed = m_bed.data();
    m_t.valid = m_valid.data();
    m_t.near_nodata_wall = m_near.data();
    m_t.manning = t.manning ? m_manning.data() : nullptr;
    m_prm = prm;
  }

  void depth(const physics::ShallowParticlesView& p, const physics::ShallowNeighbours& nb, const physics::ShallowPassParams& pp) override {
    const auto n = static_cast<std::size_t>(p.n);
    for (auto [mine, host] : fields(p)) mine->assign(host, host + n);
    m_volume.assign(p.volume, p.volume + n);
    m_start.assign(nb.start, nb.start + static_cast<std::size_t>(nb.nbx) * nb.nby + 1);
    m_nb = nb;
    m_nb.start = m_start.data();
    m_nb.cell_h = nullptr;
    const physics::ShallowParticlesView q = view(p.n);
    for (std::int64_t i = 0; i < p.n; ++i) physics::shallow_depth(q, m_nb, m_t, m_prm, pp, i);
    back(p.d, m_d), back(p.h, m_h), back(p.area, m_area);
  }

  void force(const physics::ShallowParticlesView& p, const physics::ShallowNeighbours& nb, const physics::ShallowPassParams& pp) override {
    expect_unchanged(p, "force");
    if (!nb.cell_h) throw Error("mirror passes: the force pass needs the neighbour cells' largest h");
    m_cell_h.assign(nb.cell_h, nb.cell_h + static_cast<std::size_t>(nb.nbx) * nb.nby);
    m_nb.cell_h = m_cell_h.data();
    const physics::ShallowParticlesView q = view(p.n);
    for (std::int64_t i = 0; i < p.n; ++i) physics::shallow_force(q, m_nb, m_t, m_prm, pp, i);
    back(p.ax, m_ax), back(p.ay, m_ay);
  }

  void kick_drift(const physics::ShallowParticlesView& p, float dt, std::uint8_t* leaving, std::uint8_t* not_finite) override {
    expect_unchanged(p, "kick_drift");
    const physics::ShallowParticlesView q = view(p.n);
    for (std::int64_t i = 0; i < p.n; ++i) physics::shallow_kick_drift_flags(q, m_t, m_prm, dt, i, leaving, not_finite);
    back(p.u, m_u), back(p.v, m_v), back(p.x, m_x), back(p.y, m_y);
  }

private:
  [[nodiscard]] std::vector<std::pair<std::vector<float>*, float*>> fields(const physics::ShallowParticlesView& p) {
    return {{&m_x, p.x}, {&m_y, p.y}, {&m_u, p.u}, {&m_v, p.v}, {&m_d, p.d}, {&m_h, p.h}, {&m_area, p.area}, {&m_ax, p.ax}, {&m_ay, p.ay}};
  }
  [[nodiscard]] physics::ShallowParticlesView view(std::int64_t n) {
    return {m_x.data(), m_y.data(), m_u.data(), m_v.data(), m_d.data(), m_h.data(), m_area.data(), m_ax.data(), m_ay.data(), m_volume.data(), n};
  }
  static void back(float* host, const std::vector<float>& mine) { std::memcpy(host, mine.data(), mine.size() * sizeof(float)); }
  /// The solver may change nothing in the particles between the passes of a step (a device would not see it).
  void expect_unchanged(const physics::ShallowParticlesView& p, const char* pass) {
    const auto n = static_cast<std::size_t>(p.n);
    bool same = n == m_x.size() && std::memcmp(p.volume, m_volume.data(), n * sizeof(VolumeCount)) == 0;
    for (auto [mine, host] : fields(p)) same = same && std::memcmp(host, mine->data(), n * sizeof(float)) == 0;
    if (!same) throw Error(std::string("mirror passes: the particles changed on the host between the depth pass and the ") + pass + " pass");
  }

  std::vector<float> m_bed, m_manning;
  std::vector<std::uint8_t> m_valid, m_near;
  physics::ShallowTerrainView m_t{};
  physics::ShallowParams m_prm{};
  std::vector<float> m_x, m_y, m_u, m_v, m_d, m_h, m_area, m_ax, m_ay, m_cell_h;
  std::vector<VolumeCount> m_volume;
  std::vector<std::uint32_t> m_start;
  physics::ShallowNeighbours m_nb{};
};

}  // namespace

std::unique_ptr<shallow::ParticlePasses> make_mirror_passes() { return std::make_unique<MirrorPasses>(); }

terrain::Terrain open_slope() {
  return shaped_terrain(40, 20, 1.0, [](double x, double y) {
    return 0.03 * (40.0 - x) - 0.3 * std::exp(-((x - 25) * (x - 25) + (y - 10) * (y - 10)) / 12.0);
  });
}

shallow::SolverState run_open_slope(std::unique_ptr<shallow::ParticlePasses> passes, int steps) {
  const terrain::Terrain t = open_slope();
  shallow::ShallowConfig c;
  c.edges_open = true;
  auto s = shallow::make_cpu_solver(t, c, nullptr, std::move(passes));
  s->add_particles(fill_to_surface(t, 1.0, [&](double x, double y) { return x < 13 ? bed_at(t, x, y) + 1.0 : -1e9; }));
  for (int k = 0; k < steps; ++k) {
    if (k % 10 == 0) {
      (void)s->wet_cells();
      s->add_cell_volume(core::Grid<VolumeCount>(t.nx(), t.ny(), static_cast<VolumeCount>(2e-3 / physics::k_volume_unit_m3)));
    }
    (void)s->step(std::min(0.2, s->stable_dt()));
  }
  shallow::SolverState st = s->save_state();
  st.splits = s->splits();
  st.merges = s->merges();
  return st;
}

}  // namespace rainflood::test_support
