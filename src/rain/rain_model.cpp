#include "rain/rain_model.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace rainflood::rain {

RainModel::RainModel(RainSetup setup, Storm storm, float cell_dx, float cell_dy)
    : m_setup(std::move(setup)), m_storm(std::move(storm)), m_cell_dx(cell_dx), m_cell_dy(cell_dy) {}

RainModel::~RainModel() = default;

physics::RainStepParams RainModel::base_params() const {
  physics::RainStepParams p{};
  const RainConfig& c = m_setup.config;
  p.target_vx = static_cast<float>(c.wind_east_m_s);
  p.target_vy = static_cast<float>(-c.wind_north_m_s);  // local y points south
  p.target_vz = static_cast<float>(-m_setup.terminal_velocity_m_s);
  p.drag = c.drag;
  p.site_nx = m_setup.site_nx;
  p.site_dx = static_cast<float>(m_setup.site_dx);
  p.site_dy = static_cast<float>(m_setup.site_dy);
  p.site_x0 = 0.0f;
  p.site_y0 = 0.0f;
  p.birth_z = static_cast<float>(m_setup.birth_z);
  p.birth_jitter_z = static_cast<float>(c.birth_jitter_m);
  p.velocity_jitter = static_cast<float>(c.velocity_jitter_m_s);
  p.seed_lo = static_cast<std::uint32_t>(c.seed);
  p.seed_hi = static_cast<std::uint32_t>(c.seed >> 32);
  p.max_cells_per_step = 4096;
  p.first_drop = m_setup.first_drop;
  p.site_gain_rate = nullptr;
  return p;
}

physics::RainStepParams RainModel::initial_params() const {
  physics::RainStepParams p = base_params();
  p.step = 0;
  return p;
}

double RainModel::max_step(double dt) const {
  const double bp = m_storm.next_breakpoint(m_time);
  return std::min(dt, bp - m_time);
}

void RainModel::update_site_rates(double t) {
  if (!m_storm.gridded()) return;
  const int frame = m_storm.frame_at(t);
  if (frame == m_frame) return;
  m_frame = frame;
  m_site_rates.assign(m_setup.drop_site.empty() ? 0 : static_cast<std::size_t>(m_setup.site_nx) * m_setup.site_ny, 0.0);
  if (frame >= 0) {
    const auto& field = m_storm.frames[static_cast<std::size_t>(frame)].intensity_m_s;
    const double area_counts = m_setup.site_area_m2() / physics::k_volume_unit_m3;
    for (std::uint32_t site : m_setup.drop_site) {
      double x = 0;
      double y = 0;
      m_setup.site_centre(site, x, y);
      const int ix = std::clamp(static_cast<int>(x / m_cell_dx), 0, field.nx - 1);
      const int iy = std::clamp(static_cast<int>(y / m_cell_dy), 0, field.ny - 1);
      const float v = field.at(ix, iy);
      m_site_rates[site] = std::isfinite(v) ? static_cast<double>(v) * area_counts : 0.0;
    }
  }
  upload_site_rates(m_site_rates);
}

void RainModel::step(double dt) {
  if (!(dt > 0)) throw Error("rain: step of " + std::to_string(dt) + " s; expected > 0");
  const double t0 = m_time;
  const double t1 = t0 + dt;
  if (t1 > m_storm.next_breakpoint(t0) * (1.0 + 1e-12) + 1e-9)
    throw Error("rain: a step from " + std::to_string(t0) + " s to " + std::to_string(t1) +
                " s crosses a storm breakpoint; use max_step()");
  update_site_rates(t0);
  physics::RainStepParams p = base_params();
  p.dt = static_cast<float>(dt);
  p.dt_seconds = dt;
  if (p.drag) {
    const double decay = std::exp(-dt / m_setup.relaxation_time_s);
    p.decay = static_cast<float>(decay);
    p.relax_length_factor = static_cast<float>(m_setup.relaxation_time_s * (1.0 - decay));
  } else {
    p.no_drag_gravity_drop = static_cast<float>(0.5 * 9.81 * dt * dt);
    p.no_drag_gravity_dv = static_cast<float>(9.81 * dt);
  }
  p.step = ++m_step;
  if (m_storm.gridded()) {
    p.uniform_gain = 0;
    p.site_gain_rate = nullptr;  // the backend substitutes its own copy of the uploaded rates
  } else {
    // Telescoping: the counts gathered up to t are round(P(t) A / unit), so no rounding accumulates.
    const double per_site = m_setup.site_area_m2() / physics::k_volume_unit_m3;
    const auto c0 = static_cast<physics::VolumeCount>(std::llround(m_storm.uniform.cumulative_depth_m(t0) * per_site));
    const auto c1 = static_cast<physics::VolumeCount>(std::llround(m_storm.uniform.cumulative_depth_m(t1) * per_site));
    p.uniform_gain = c1 - c0;
  }
  advance(p);
  m_time = t1;
}

RainState RainModel::save_state() {
  RainState st;
  save_arrays(st);
  st.drained = m_drained;
  st.time = m_time;
  st.step = m_step;
  return st;
}

void RainModel::restore_state(const RainState& st) {
  restore_arrays(st);
  m_drained = st.drained;
  m_time = st.time;
  m_step = st.step;
  m_frame = -2;  // gridded storms: the rates of the frame at m_time are uploaded again on the next step
}

}  // namespace rainflood::rain
