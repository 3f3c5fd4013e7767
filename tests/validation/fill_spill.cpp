#include "fill_spill.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <queue>
#include <vector>

namespace rainflood::validation {
namespace {

constexpr int k_dx[8] = {1, 1, 0, -1, -1, -1, 0, 1};
constexpr int k_dy[8] = {0, 1, 1, 1, 0, -1, -1, -1};

struct Lake {
  std::vector<std::size_t> cells;
  // Boundary cells not yet in the lake, lowest first (elevation, index).
  std::priority_queue<std::pair<float, std::size_t>, std::vector<std::pair<float, std::size_t>>, std::greater<>> rim;
  double level = 0;
  double excess = 0;  ///< water not yet placed [m3]
  int merged_into = -1;
};

}  // namespace

FillSpillResult fill_spill_merge(const core::Grid<float>& z, const core::Grid<float>& water, double area) {
  const int nx = z.nx, ny = z.ny;
  const std::size_t n = z.size();
  auto valid = [&](int x, int y) { return x >= 0 && y >= 0 && x < nx && y < ny && !std::isnan(z.at(x, y)); };
  // 1. Steepest D8 descent (distance-weighted); -1 at a pit.
  std::vector<long> down(n, -1);
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      if (!valid(x, y)) continue;
      double best = 0;
      for (int k = 0; k < 8; ++k) {
        const int u = x + k_dx[k], v = y + k_dy[k];
        if (!valid(u, v)) continue;
        const double slope = (z.at(x, y) - z.at(u, v)) / ((k & 1) ? std::sqrt(2.0) : 1.0);
        if (slope > best) {
          best = slope;
          down[z.index(x, y)] = static_cast<long>(z.index(u, v));
        }
      }
    }
  auto pit_of = [&](std::size_t c) {
    while (down[c] >= 0) c = static_cast<std::size_t>(down[c]);
    return c;
  };
  // 2. One lake per pit, holding its catchment's water.
  std::vector<int> lake_of_pit(n, -1);
  std::vector<int> owner(n, -1);  // the lake a cell is flooded by
  std::vector<Lake> lakes;
  auto find = [&](int l) {
    while (lakes[static_cast<std::size_t>(l)].merged_into >= 0) l = lakes[static_cast<std::size_t>(l)].merged_into;
    return l;
  };
  for (std::size_t c = 0; c < n; ++c) {
    if (std::isnan(z.data[c]) || down[c] >= 0) continue;
    lake_of_pit[c] = static_cast<int>(lakes.size());
    Lake l;
    l.level = z.data[c];
    l.rim.push({z.data[c], c});
    lakes.push_back(std::move(l));
  }
  for (std::size_t c = 0; c < n; ++c)
    if (!std::isnan(z.data[c]) && water.data[c] > 0)
      lakes[static_cast<std::size_t>(lake_of_pit[pit_of(c)])].excess += static_cast<double>(water.data[c]) * area;
  // 3. Fill. A lake takes its lowest rim cell while it has water for it; a rim cell that leads down
  //    to another lake is a spill point: the excess goes on to that lake, or, when that lake has
  //    risen to this level and floods the cell too, the two merge.
  // Lake `other` joins lake `id`: they meet at one level and fill as one.
  auto merge = [&](int id, int other) {
    Lake& l = lakes[static_cast<std::size_t>(id)];
    Lake& o = lakes[static_cast<std::size_t>(other)];
    o.merged_into = id;
    for (std::size_t k : o.cells) owner[k] = id;
    l.cells.insert(l.cells.end(), o.cells.begin(), o.cells.end());
    o.cells.clear();
    while (!o.rim.empty()) {
      l.rim.push(o.rim.top());
      o.rim.pop();
    }
    l.excess += o.excess;
    o.excess = 0;
    l.level = std::max(l.level, o.level);
  };
  std::vector<int> work(lakes.size());
  std::iota(work.begin(), work.end(), 0);
  while (!work.empty()) {
    const int id = find(work.back());
    work.pop_back();
    Lake& l = lakes[static_cast<std::size_t>(id)];
    while (l.excess > 0 && !l.rim.empty()) {
      const auto [zc, c] = l.rim.top();
      if (owner[c] == id) {
        l.rim.pop();
        continue;
      }
      const double raise = std::max(0.0, static_cast<double>(zc) - l.level);
      const double area_now = static_cast<double>(l.cells.size()) * area;
      if (area_now > 0 && l.excess < raise * area_now) {
        l.level += l.excess / area_now;
        l.excess = 0;
        break;
      }
      l.excess -= raise * area_now;
      l.level = std::max(l.level, static_cast<double>(zc));
      if (owner[c] >= 0) {  // another lake holds this cell: they meet at this level
        merge(id, find(owner[c]));
        l.rim.pop();
        continue;
      }
      // Does c lead down to another lake (a lower neighbour outside this lake)?
      const int cx = static_cast<int>(c % static_cast<std::size_t>(nx)), cy = static_cast<int>(c / static_cast<std::size_t>(nx));
      long spill_to = -1;
      for (int k = 0; k < 8 && spill_to < 0; ++k) {
        const int u = cx + k_dx[k], v = cy + k_dy[k];
        if (!valid(u, v)) continue;
        const std::size_t d = z.index(u, v);
        if (z.data[d] < zc && owner[d] != id) spill_to = static_cast<long>(d);
      }
      if (spill_to >= 0 && !l.cells.empty()) {
        const auto d = static_cast<std::size_t>(spill_to);
        const int target = owner[d] >= 0 ? find(owner[d]) : find(lake_of_pit[pit_of(d)]);
        if (target != id) {
          if (lakes[static_cast<std::size_t>(target)].level >= static_cast<double>(zc)) {
            merge(id, target);  // the other side stands at this spill level too: one lake from here
          } else {
            // Full at this spill level: the rest runs on; this lake waits until the other rises to it.
            lakes[static_cast<std::size_t>(target)].excess += l.excess;
            l.excess = 0;
            work.push_back(target);
            break;
          }
        }
      }
      l.rim.pop();
      owner[c] = id;
      l.cells.push_back(c);
      for (int k = 0; k < 8; ++k) {
        const int u = cx + k_dx[k], v = cy + k_dy[k];
        if (valid(u, v) && owner[z.index(u, v)] != id) l.rim.push({z.at(u, v), z.index(u, v)});
      }
    }
    if (l.excess > 0 && l.rim.empty() && !l.cells.empty()) {  // the whole closed domain is one lake
      l.level += l.excess / (static_cast<double>(l.cells.size()) * area);
      l.excess = 0;
    }
  }
  FillSpillResult r;
  r.depth = core::Grid<float>(nx, ny, 0.0f);
  for (std::size_t c = 0; c < n; ++c) {
    if (std::isnan(z.data[c])) {
      r.depth.data[c] = std::nanf("");
      continue;
    }
    if (owner[c] < 0) continue;
    const double d = lakes[static_cast<std::size_t>(find(owner[c]))].level - z.data[c];
    r.depth.data[c] = static_cast<float>(std::max(0.0, d));
    r.held_m3 += std::max(0.0, d) * area;
  }
  std::vector<char> wet(lakes.size(), 0);
  for (std::size_t c = 0; c < n; ++c)
    if (owner[c] >= 0 && r.depth.data[c] > 0) wet[static_cast<std::size_t>(find(owner[c]))] = 1;
  r.lakes = static_cast<int>(std::count(wet.begin(), wet.end(), 1));
  return r;
}

}  // namespace rainflood::validation
