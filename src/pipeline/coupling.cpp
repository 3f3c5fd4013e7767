#include "pipeline/coupling.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.hpp"
#include "sph/births.hpp"

namespace rainflood::pipeline {

namespace {
__extension__ typedef __int128 SignedTotal;
SignedTotal signed_error(const WaterBalance& b) {
  const auto have = static_cast<SignedTotal>(b.held + b.matrix_remainder + b.inflow_remainder + b.outflow + b.infiltrated);
  const auto given = static_cast<SignedTotal>(b.initial + b.rain_delivered + b.inflow_delivered);
  return have - given;
}
}  // namespace

double WaterBalance::error_m3() const { return static_cast<double>(signed_error(*this)) * physics::k_volume_unit_m3; }
bool WaterBalance::closes() const { return signed_error(*this) == 0; }

Coupling::Coupling(const terrain::Terrain& terrain, std::unique_ptr<rain::RainModel> rain,
                   std::unique_ptr<sph::Solver> sph, sph::InflowSet inflows, std::uint64_t seed)
    : m_terrain(terrain),
      m_rain(std::move(rain)),
      m_sph(std::move(sph)),
      m_particles(*m_sph),
      m_hand_off(make_host_hand_off(terrain, m_rain.get(), *m_sph, nullptr)),
      m_inflows(std::move(inflows)),
      m_seed(seed),
      m_bed(m_inflows.sources().empty() ? core::Grid<float>() : sph::bed_elevations(terrain, m_sph->datum())) {}

void Coupling::set_carpet(carpet::Carpet* carpet) {
  m_hand_off = make_host_hand_off(m_terrain, m_rain.get(), *m_sph, carpet);
}

CoupledStep Coupling::step(double dt) {
  const auto t0 = std::chrono::steady_clock::now();
  if (m_rain) {
    m_rain->step(dt);
    if (m_time_stages) m_rain->synchronize();
  }
  m_time += dt;
  m_last = CoupledStep{};
  if (m_time_stages) m_last.seconds.rain = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double lag = m_time - m_sph->time();
  // Step the SPH now if waiting one more rain step would exceed its stable step (DESIGN.md §1).
  if (lag + dt > m_soil.catch_up_within(m_sph->stable_dt())) catch_up();
  // The full balance() less the rain's matrix terms, which cancel (delivered = matrix remainder +
  // drained): the same exact error, without summing the precipitation matrix every step.
  WaterBalance b = sph_side_balance();
  b.rain_delivered = m_rain ? m_rain->drained() : 0;
  if (!b.closes()) {
    std::ostringstream msg;
    msg << "water balance: " << b.error_m3() << " m^3 unaccounted for at t = " << m_time << " s";
    throw Error(msg.str());
  }
  return m_last;
}

void Coupling::catch_up() {
  const auto t0 = std::chrono::steady_clock::now();
  const sph::SphRun& run = m_sph->run();
  if (m_soil.active()) infiltrate(m_time - m_sph->time());
  ++m_births_step;
  m_last.births = m_hand_off->rain_births(m_seed, m_births_step);
  if (!m_inflows.sources().empty()) {
    const sph::BirthContext where{&m_bed, &m_particles.get(), m_terrain.dx, m_terrain.dy, run.spacing_m, m_seed};
    sph::ParticleBatch batch;
    m_inflows.advance(m_time, where, batch);
    if (batch.size()) m_sph->add_particles(batch);
    m_last.births += static_cast<std::int64_t>(batch.size());
  } else {
    sph::ParticleBatch none;
    m_inflows.advance(m_time, {}, none);  // keeps its clock: no sources, no births
  }
  m_born += m_last.births;

  const double lag = m_time - m_sph->time();
  const double stable = m_sph->stable_dt();
  const int n = std::max(1, static_cast<int>(std::ceil(lag / stable - 1e-9)));
  const double sub = lag / n;
  for (int k = 0; k < n; ++k) m_last.retries += m_sph->step(sub).retries;
  m_last.sph_substeps = n;
  m_last.sph_dt = sub;
  m_particles.invalidate();
  const auto t1 = std::chrono::steady_clock::now();
  m_hand_off->surface_to_rain(lag, m_particles);
  if (m_time_stages) {
    if (m_rain) m_rain->synchronize();
    const auto t2 = std::chrono::steady_clock::now();
    m_last.seconds.sph = std::chrono::duration<double>(t1 - t0).count();
    m_last.seconds.carpet = std::chrono::duration<double>(t2 - t1).count();
  }
}

void Coupling::infiltrate(double dt) {
  using physics::VolumeCount;
  core::Grid<VolumeCount> cap = m_soil.capacity(dt);
  core::Grid<VolumeCount> taken(cap.nx, cap.ny, 0);
  // The rain waiting in the matrix (not yet a whole particle) first.
  if (m_rain) {
    taken = m_rain->take_volume(cap);
    for (std::size_t c = 0; c < cap.size(); ++c) cap.data[c] -= taken.data[c];
  }
  // Then whole particles touching the bed (centre within one spacing of it): a cell banks its capacity
  // while such particles sit in it, and gives the soil one, the lowest first, per particle volume banked.
  // Capacity over a cell without contact, or beyond its contact water, is not kept.
  if (m_bed.size() == 0) m_bed = sph::bed_elevations(m_terrain, m_sph->datum());
  const sph::ParticleBatch& p = m_particles.get();
  const auto contact = static_cast<float>(m_sph->run().spacing_m);
  struct Touching {
    std::size_t cell;
    float z;
    std::size_t i;
  };
  std::vector<Touching> touching;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::size_t c = terrain::cell_of(m_terrain, p.x[i], p.y[i]);
    if (p.z[i] - m_bed.data[c] <= contact) touching.push_back({c, p.z[i], i});
  }
  std::sort(touching.begin(), touching.end(),
            [](const Touching& a, const Touching& b) { return a.cell != b.cell ? a.cell < b.cell : (a.z != b.z ? a.z < b.z : a.i < b.i); });
  const VolumeCount V = m_sph->run().particle_volume;
  std::vector<VolumeCount>& credit = m_soil.credit();
  std::vector<std::uint8_t> in_contact(cap.size(), 0);
  std::vector<std::uint8_t> gone(p.size(), 0);
  std::size_t removed = 0;
  for (std::size_t k = 0; k < touching.size();) {
    const std::size_t c = touching[k].cell;
    in_contact[c] = 1;
    credit[c] += cap.data[c];
    for (; k < touching.size() && touching[k].cell == c; ++k) {
      if (credit[c] < V) continue;
      gone[touching[k].i] = 1;
      credit[c] -= V;
      taken.data[c] += V;
      ++removed;
    }
    if (credit[c] >= V) credit[c] = 0;  // more capacity than contact water: the rest is not kept
  }
  for (std::size_t c = 0; c < cap.size(); ++c)
    if (!in_contact[c]) credit[c] = 0;
  if (removed > 0) {
    sph::SolverState st = m_sph->save_state();
    sph::ParticleBatch& q = st.particles;
    std::size_t w = 0;
    for (std::size_t i = 0; i < q.size(); ++i) {
      if (gone[i]) continue;
      q.x[w] = q.x[i], q.y[w] = q.y[i], q.z[w] = q.z[i];
      q.vx[w] = q.vx[i], q.vy[w] = q.vy[i], q.vz[w] = q.vz[i];
      ++w;
    }
    for (auto* a : {&q.x, &q.y, &q.z, &q.vx, &q.vy, &q.vz}) a->resize(w);
    m_sph->restore_state(st);
    m_particles.invalidate();
  }
  m_soil.book(taken);
}

void Coupling::restore_state(const State& s) {
  m_time = s.time;
  m_births_step = s.births_step;
  m_born = s.born;
  m_initial = s.initial;
  m_particles.invalidate();
  m_hand_off->restore_surface(s.surface);
}

void Coupling::add_initial_water(const sph::ParticleBatch& batch) {
  m_sph->add_particles(batch);
  m_initial += static_cast<physics::VolumeTotal>(batch.size()) * m_sph->run().particle_volume;
  m_particles.invalidate();
}

WaterBalance Coupling::sph_side_balance() const {
  WaterBalance b;
  const physics::VolumeTotal v = m_sph->run().particle_volume;
  b.inflow_delivered = m_inflows.delivered();
  b.inflow_remainder = m_inflows.remainder();
  b.initial = m_initial;
  b.held = static_cast<physics::VolumeTotal>(m_sph->particle_count()) * v;
  b.outflow = static_cast<physics::VolumeTotal>(m_sph->outflow_count()) * v;
  b.infiltrated = m_soil.total();
  return b;
}

void add_rain_terms(WaterBalance& b, rain::RainModel& rain) { add_rain_terms(b, rain.totals()); }

void add_rain_terms(WaterBalance& b, const rain::RainTotals& t) {
  b.rain_delivered = t.delivered;
  b.rain_in_flight = t.in_flight;
  b.rain_outside = t.outside;
  b.matrix_remainder = t.delivered - t.drained;
}

WaterBalance Coupling::balance() {
  WaterBalance b = sph_side_balance();
  if (m_rain) add_rain_terms(b, *m_rain);
  return b;
}

}  // namespace rainflood::pipeline
