#include "rain/rain_over_ranks.hpp"

#include <string>
#include <utility>

#include "core/error.hpp"

namespace rainflood::rain {
namespace {

PrecipitationMatrix zero_like(const PrecipitationMatrix& m) {
  return {core::Grid<std::uint32_t>(m.hits.nx, m.hits.ny, 0u), core::Grid<physics::VolumeCount>(m.volume.nx, m.volume.ny, 0)};
}

template <class T>
std::vector<T> slice(const std::vector<T>& v, std::int64_t lo, std::int64_t n) {
  return {v.begin() + lo, v.begin() + lo + n};
}

}  // namespace

RainOverRanks::RainOverRanks(std::shared_ptr<parallel::Comm> comm, RainModel& rain)
    : m_comm(std::move(comm)), m_merged(zero_like(rain.read_matrix())) {}

void RainOverRanks::merge(RainModel& rain) {
  const PrecipitationMatrix now = rain.read_matrix();
  // This rank's hits since the last merge, as (cell, volume, hits) for the cells that changed.
  std::vector<std::uint64_t> cells;
  std::vector<physics::VolumeCount> volume;
  std::vector<std::uint32_t> hits;
  for (std::size_t c = 0; c < now.volume.size(); ++c) {
    const physics::VolumeCount v = now.volume.data[c], was = m_merged.volume.data[c];
    const std::uint32_t h = now.hits.data[c], was_h = m_merged.hits.data[c];
    if (v == was && h == was_h) continue;
    if (v < was || h < was_h)
      throw Error("rain over ranks: cell " + std::to_string(c) + " of the matrix lost water since the last merge (a drain "
                  "without settle())");
    cells.push_back(c);
    volume.push_back(v - was);
    hits.push_back(h - was_h);
  }
  parallel::Writer w;
  w.put_array(cells);
  w.put_array(volume);
  w.put_array(hits);
  const parallel::Bytes all = m_comm->all_gather(w.take());
  parallel::Reader r(all);
  while (!r.done()) {
    cells.clear();
    volume.clear();
    hits.clear();
    r.get_array_append(cells);
    r.get_array_append(volume);
    r.get_array_append(hits);
    for (std::size_t k = 0; k < cells.size(); ++k) {
      m_merged.volume.data[cells[k]] += volume[k];
      m_merged.hits.data[cells[k]] += hits[k];
    }
  }
  rain.write_matrix(m_merged);
}

void RainOverRanks::settle(RainModel& rain) { m_merged = rain.read_matrix(); }

RainTotals RainOverRanks::totals(RainModel& rain) {
  const RainTotals mine = rain.totals();
  const PrecipitationMatrix now = rain.read_matrix();
  physics::VolumeTotal merged_volume = 0, merged_hits = 0, hits_now = 0;
  for (std::size_t c = 0; c < now.volume.size(); ++c) {
    merged_volume += m_merged.volume.data[c];
    merged_hits += m_merged.hits.data[c];
    hits_now += now.hits.data[c];
  }
  // Each rank's matrix is the merged one plus its own new hits: the new hits are summed, the merged
  // part counted once. The hits are read off the matrix, as both backends keep it.
  std::vector<physics::VolumeTotal> v{mine.delivered - mine.drained - merged_volume, hits_now - merged_hits, mine.in_flight,
                                      mine.outside};
  m_comm->sum(v);
  RainTotals t;
  t.drained = mine.drained;  // every rank drains the same merged matrix
  t.delivered = merged_volume + mine.drained + v[0];
  t.hits = static_cast<std::uint64_t>(merged_hits + v[1]);
  t.in_flight = v[2];
  t.outside = v[3];
  return t;
}

RainState RainOverRanks::save_state(RainModel& rain) {
  merge(rain);
  RainState mine = rain.save_state();
  parallel::Writer w;
  for (const auto* a : {&mine.drops.x, &mine.drops.y, &mine.drops.z, &mine.drops.vx, &mine.drops.vy, &mine.drops.vz}) w.put_array(*a);
  w.put_array(mine.drops.carried);
  const parallel::Bytes all = m_comm->all_gather(w.take());
  RainState whole = mine;
  whole.drops = {};
  parallel::Reader r(all);
  while (!r.done()) {
    for (auto* a : {&whole.drops.x, &whole.drops.y, &whole.drops.z, &whole.drops.vx, &whole.drops.vy, &whole.drops.vz})
      r.get_array_append(*a);
    r.get_array_append(whole.drops.carried);
  }
  std::vector<physics::VolumeTotal> outside{mine.outside};
  m_comm->sum(outside);
  whole.outside = outside[0];
  whole.hits = 0;
  for (auto h : m_merged.hits.data) whole.hits += h;
  return whole;
}

void RainOverRanks::restore_state(RainModel& rain, const RainState& whole) {
  const RainSetup& s = rain.setup();
  if (static_cast<std::int64_t>(whole.drops.x.size()) != s.all_drops)
    throw Error("checkpoint: the rain has " + std::to_string(whole.drops.x.size()) + " drops; this run has " +
                std::to_string(s.all_drops) + " (the same scenario and DEM were expected)");
  const std::int64_t lo = s.first_drop, n = s.drop_count();
  RainState part;
  part.drops = {slice(whole.drops.x, lo, n),  slice(whole.drops.y, lo, n),  slice(whole.drops.z, lo, n),
                slice(whole.drops.vx, lo, n), slice(whole.drops.vy, lo, n), slice(whole.drops.vz, lo, n),
                slice(whole.drops.carried, lo, n)};
  part.matrix = whole.matrix;
  // The counters of hits and drops gone outside: rank 0 carries the whole run's, the others start at 0.
  part.outside = m_comm->rank() == 0 ? whole.outside : 0;
  part.hits = m_comm->rank() == 0 ? whole.hits : 0;
  part.drained = whole.drained;
  part.time = whole.time;
  part.step = whole.step;
  rain.restore_state(part);
  m_merged = whole.matrix;
}

}  // namespace rainflood::rain
