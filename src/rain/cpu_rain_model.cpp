// The CPU backend of the rain model: OpenMP over drops, the shared per-drop physics of
// physics/rain_drop.hpp, integer atomics on the precipitation matrix (order-independent, so
// every thread count gives the same matrix).
#include <omp.h>

#include <algorithm>

#include "core/error.hpp"
#include "rain/rain_model.hpp"

namespace rainflood::rain {
namespace {

class CpuRainModel final : public RainModel {
public:
  CpuRainModel(RainSetup setup, Storm storm, const core::Grid<float>& heights, float cell_dx, float cell_dy)
      : RainModel(std::move(setup), std::move(storm), cell_dx, cell_dy), m_heights(heights) {
    const auto n = static_cast<std::size_t>(m_setup.drop_count());
    for (auto* v : {&m_x, &m_y, &m_z, &m_vx, &m_vy, &m_vz}) v->assign(n, 0.0f);
    m_carried.assign(n, 0);
    m_hits = core::Grid<std::uint32_t>(heights.nx, heights.ny, 0);
    m_volume = core::Grid<physics::VolumeCount>(heights.nx, heights.ny, 0);
    const physics::DropView d = view();
    const physics::RainStepParams p = initial_params();
    const auto low = static_cast<float>(m_setup.fill_low_z);
#pragma omp parallel for schedule(static)
    for (std::int64_t i = 0; i < d.n; ++i) physics::respawn_drop(d, i, p, low);
  }

  [[nodiscard]] std::string backend_name() const override {
    return "cpu-openmp (" + std::to_string(omp_get_max_threads()) + " threads)";
  }

  void set_height_field(const core::Grid<float>& heights) override { m_heights = heights; }

  PrecipitationMatrix read_matrix() override { return {m_hits, m_volume}; }

  void write_matrix(const PrecipitationMatrix& matrix) override {
    if (matrix.volume.size() != m_volume.size() || matrix.hits.size() != m_hits.size())
      throw Error("rain: write_matrix: the matrix is not on this run's grid");
    m_hits = matrix.hits;
    m_volume = matrix.volume;
  }

  DropSnapshot read_drops() override { return {m_x, m_y, m_z, m_vx, m_vy, m_vz, m_carried}; }

  RainTotals totals() override {
    RainTotals t;
    for (auto v : m_volume.data) t.delivered += v;
    t.delivered += m_drained;
    t.drained = m_drained;
    for (auto v : m_carried) t.in_flight += v;
    t.outside = m_outside;
    t.hits = m_hit_count;
    return t;
  }

  core::Grid<std::uint32_t> drain_particles(physics::VolumeCount particle_volume) override {
    core::Grid<std::uint32_t> births(m_volume.nx, m_volume.ny, 0);
    std::uint64_t drained = 0;  // one step's drain is far below 2^64 counts (1.8e7 m^3)
    const auto cells = static_cast<std::int64_t>(m_volume.size());
#pragma omp parallel for schedule(static) reduction(+ : drained)
    for (std::int64_t c = 0; c < cells; ++c) {
      const physics::VolumeCount n = m_volume.data[c] / particle_volume;
      if (n == 0) continue;
      m_volume.data[c] -= n * particle_volume;
      births.data[c] = static_cast<std::uint32_t>(n);
      drained += n * particle_volume;
    }
    m_drained += drained;
    return births;
  }

  core::Grid<physics::VolumeCount> drain_volume(const core::Grid<std::uint8_t>& take, physics::VolumeCount min_volume) override {
    core::Grid<physics::VolumeCount> out(m_volume.nx, m_volume.ny, 0);
    // A 128-bit sum, serial: a whole domain's water can pass 2^64 counts (1.8e7 m3) in one call.
    physics::VolumeTotal drained = 0;
    for (std::size_t c = 0; c < m_volume.size(); ++c) {
      const physics::VolumeCount v = m_volume.data[c];
      if (v == 0 || (!take.data[c] && v < min_volume)) continue;
      out.data[c] = v;
      m_volume.data[c] = 0;
      drained += v;
    }
    m_drained += drained;
    return out;
  }

  core::Grid<physics::VolumeCount> take_volume(const core::Grid<physics::VolumeCount>& limit) override {
    core::Grid<physics::VolumeCount> out(m_volume.nx, m_volume.ny, 0);
    physics::VolumeTotal taken = 0;
    for (std::size_t c = 0; c < m_volume.size(); ++c) {
      const physics::VolumeCount t = std::min(m_volume.data[c], limit.data[c]);
      if (t == 0) continue;
      out.data[c] = t;
      m_volume.data[c] -= t;
      taken += t;
    }
    m_drained += taken;
    return out;
  }

protected:
  void save_arrays(RainState& st) override {
    st.drops = read_drops();
    st.matrix = read_matrix();
    st.outside = m_outside;
    st.hits = m_hit_count;
  }

  void restore_arrays(const RainState& st) override {
    if (st.drops.x.size() != m_x.size() || st.matrix.volume.size() != m_volume.size())
      throw Error("rain: checkpoint does not match this run's drops or grid");
    m_x = st.drops.x;
    m_y = st.drops.y;
    m_z = st.drops.z;
    m_vx = st.drops.vx;
    m_vy = st.drops.vy;
    m_vz = st.drops.vz;
    m_carried = st.drops.carried;
    m_hits = st.matrix.hits;
    m_volume = st.matrix.volume;
    m_outside = st.outside;
    m_hit_count = st.hits;
  }

  void upload_site_rates(const std::vector<double>& /*rates*/) override {}

  void advance(const physics::RainStepParams& params) override {
    physics::RainStepParams p = params;
    if (m_storm.gridded()) p.site_gain_rate = site_rates().data();
    const physics::DropView d = view();
    const physics::HeightFieldView h{m_heights.data.data(), m_heights.nx, m_heights.ny, m_cell_dx, m_cell_dy};
    const physics::PrecipitationView m{m_hits.data.data(), m_volume.data.data(), m_hits.nx, m_hits.ny, m_cell_dx,
                                       m_cell_dy};
    const auto low = static_cast<float>(m_setup.fill_low_z);
    physics::VolumeCount outside = 0;
    std::uint64_t hits = 0;
#pragma omp parallel for schedule(static) reduction(+ : outside, hits)
    for (std::int64_t i = 0; i < d.n; ++i) {
      d.carried[i] += physics::step_gain(d, i, p);
      float hx = 0;
      float hy = 0;
      const physics::DropFate fate = physics::advance_drop(d, i, p, h, hx, hy);
      if (fate == physics::DropFate::Flying) continue;
      std::int64_t cell = 0;
      if (fate == physics::DropFate::Hit && physics::matrix_cell(m, hx, hy, cell)) {
#pragma omp atomic
        m.hits[cell] += 1u;
#pragma omp atomic
        m.volume[cell] += d.carried[i];
        ++hits;
      } else {
        outside += d.carried[i];
      }
      d.carried[i] = 0;
      physics::respawn_drop(d, i, p, low);
    }
    m_outside += outside;
    m_hit_count += hits;
  }

private:
  physics::DropView view() {
    return {m_x.data(), m_y.data(), m_z.data(), m_vx.data(), m_vy.data(), m_vz.data(),
            m_carried.data(), m_setup.drop_site.data(), m_setup.drop_count()};
  }

  core::Grid<float> m_heights;
  std::vector<float> m_x, m_y, m_z, m_vx, m_vy, m_vz;
  std::vector<physics::VolumeCount> m_carried;
  core::Grid<std::uint32_t> m_hits;
  core::Grid<physics::VolumeCount> m_volume;
  physics::VolumeTotal m_outside = 0;
  std::uint64_t m_hit_count = 0;
};

}  // namespace

std::unique_ptr<RainModel> make_cpu_rain_model(RainSetup setup, Storm storm, const core::Grid<float>& heights,
                                               float cell_dx, float cell_dy) {
  return std::make_unique<CpuRainModel>(std::move(setup), std::move(storm), heights, cell_dx, cell_dy);
}

}  // namespace rainflood::rain
