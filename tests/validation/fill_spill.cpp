#include "fill_spill.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>
#include <vector>

namespace rainflood::validation {
namespace {

constexpr int k_dx[8] = {1, 1, 0, -1, -1, -1, 0, 1};
constexpr int k_dy[8] = {0, 1, 1, 1, 0, -1, -1, -1};

/// A node of the depression hierarchy: a cell (a leaf) or two basins joined at the level of their
/// lowest join (Kruskal order over the joins).
struct Basin {
  int a = -1, b = -1;            ///< children (-1 for a cell)
  std::size_t enter_a = 0;       ///< where water spilling over the join from b ends: the pit below its cell on a's side
  std::size_t enter_b = 0;       ///< and from a, on b's side
  double level = 0;              ///< the join's level [m]; for a cell its elevation
  double cells = 0, sum_z = 0;   ///< cells in it, and the sum of their elevations [m]
  double water = 0;              ///< water its own catchment delivers [m3]
  std::size_t first = 0, end = 0;  ///< its cells: order[first, end)
  /// Water it holds filled flat to `l` [m3], for l at or above its join (every cell in it stands no higher).
  [[nodiscard]] double capacity(double l, double area) const { return (cells * l - sum_z) * area; }
};

struct Join {
  double level;
  std::size_t u, v;
};

}  // namespace

double bilinear_diagonal_pass(double a, double b, double c, double d) {
  const double low = std::max(a, b);
  if (std::min(c, d) <= low) return low;
  if (std::isinf(c) || std::isinf(d)) return std::min(c, d);  // a wall on one side: the edge through the other
  return (a * b - c * d) / (a + b - c - d);
}

// The equilibrium as a depression hierarchy (the merge tree of the joins in rising order), which
// is what fill-spill-merge's filling and spilling amount to: every basin holds its water up to the
// level where it joins its sibling; what is beyond that runs over the join into the sibling, at the
// join's cell; two basins both full at their join fill on as one flat lake.
FillSpillResult fill_spill_merge(const core::Grid<float>& z, const core::Grid<float>& water, double area, Connectivity connectivity) {
  const int nx = z.nx, ny = z.ny;
  const std::size_t n = z.size();
  auto valid = [&](int x, int y) { return x >= 0 && y >= 0 && x < nx && y < ny && !std::isnan(z.at(x, y)); };
  const double wall = std::numeric_limits<double>::infinity();
  // The level at which water passes from (x, y) to its neighbour k: the higher of the two cells,
  // or, across a corner of the bilinear bed, the patch's saddle.
  auto join_level = [&](int x, int y, int k) {
    const int u = x + k_dx[k], v = y + k_dy[k];
    const double a = z.at(x, y), b = z.at(u, v);
    if (connectivity == Connectivity::D8 || !(k & 1)) return std::max(a, b);
    return bilinear_diagonal_pass(a, b, valid(u, y) ? z.at(u, y) : wall, valid(x, v) ? z.at(x, v) : wall);
  };
  // 1. Water runs down the steepest open descent (distance-weighted) to its pit.
  std::vector<long> down(n, -1);
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      if (!valid(x, y)) continue;
      double best = 0;
      for (int k = 0; k < 8; ++k) {
        const int u = x + k_dx[k], v = y + k_dy[k];
        if (!valid(u, v) || join_level(x, y, k) > z.at(x, y)) continue;
        const double slope = (z.at(x, y) - z.at(u, v)) / ((k & 1) ? std::sqrt(2.0) : 1.0);
        if (slope > best) {
          best = slope;
          down[z.index(x, y)] = static_cast<long>(z.index(u, v));
        }
      }
    }
  std::vector<Basin> basin(n);
  for (std::size_t c = 0; c < n; ++c) {
    basin[c].level = z.data[c];
    basin[c].cells = 1;
    basin[c].sum_z = z.data[c];
  }
  auto pit_of = [&](std::size_t c) {
    while (down[c] >= 0) c = static_cast<std::size_t>(down[c]);
    return c;
  };
  for (std::size_t c = 0; c < n; ++c)
    if (!std::isnan(z.data[c]) && water.data[c] > 0) basin[pit_of(c)].water += static_cast<double>(water.data[c]) * area;
  // 2. The hierarchy: joins in rising order (ties by cell, for a result independent of the sort).
  std::vector<Join> joins;
  joins.reserve(4 * n);
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      if (!valid(x, y)) continue;
      for (int k = 0; k < 4; ++k) {  // east, south-east, south, south-west: each join once
        const int u = x + k_dx[k], v = y + k_dy[k];
        if (valid(u, v)) joins.push_back({join_level(x, y, k), z.index(x, y), z.index(u, v)});
      }
    }
  std::sort(joins.begin(), joins.end(),
            [](const Join& p, const Join& q) { return p.level != q.level ? p.level < q.level : (p.u != q.u ? p.u < q.u : p.v < q.v); });
  std::vector<std::size_t> parent(n);  // union-find over cells
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  std::vector<int> top(n);  // the basin a set's root stands for
  std::iota(top.begin(), top.end(), 0);
  auto find = [&](std::size_t c) {
    while (parent[c] != c) c = parent[c] = parent[parent[c]];
    return c;
  };
  for (const Join& j : joins) {
    const std::size_t ru = find(j.u), rv = find(j.v);
    if (ru == rv) continue;
    Basin m;
    m.a = top[ru];
    m.b = top[rv];
    // The descent from a join's cell stays below the join's level, so its pit is on the same side.
    m.enter_a = pit_of(j.u);
    m.enter_b = pit_of(j.v);
    m.level = j.level;
    const Basin &a = basin[static_cast<std::size_t>(m.a)], &b = basin[static_cast<std::size_t>(m.b)];
    m.cells = a.cells + b.cells;
    m.sum_z = a.sum_z + b.sum_z;
    m.water = a.water + b.water;
    basin.push_back(m);
    parent[rv] = ru;
    top[ru] = static_cast<int>(basin.size() - 1);
  }
  // Each basin's cells as one range of `order` (depth first, iteratively: the tree can be deep).
  std::vector<int> roots;
  for (std::size_t c = 0; c < n; ++c)
    if (!std::isnan(z.data[c]) && find(c) == c) roots.push_back(top[c]);
  std::vector<std::size_t> order;
  order.reserve(n);
  for (const int r : roots) {
    std::vector<std::pair<int, bool>> stack{{r, false}};
    while (!stack.empty()) {
      auto [id, done] = stack.back();
      stack.pop_back();
      Basin& bs = basin[static_cast<std::size_t>(id)];
      if (bs.a < 0) {
        bs.first = order.size();
        order.push_back(static_cast<std::size_t>(id));
        bs.end = order.size();
      } else if (done) {
        bs.first = basin[static_cast<std::size_t>(bs.a)].first;
        bs.end = basin[static_cast<std::size_t>(bs.b)].end;
      } else {
        stack.push_back({id, true});
        stack.push_back({bs.b, false});
        stack.push_back({bs.a, false});
      }
    }
  }
  std::vector<std::size_t> position(n, 0);
  for (std::size_t i = 0; i < order.size(); ++i) position[order[i]] = i;
  auto holds = [&](const Basin& bs, std::size_t cell) { return position[cell] >= bs.first && position[cell] < bs.end; };

  // 3. Down from each root: a basin with its own water and what spilled into it (cell, m3).
  FillSpillResult r;
  r.depth = core::Grid<float>(nx, ny, 0.0f);
  for (std::size_t c = 0; c < n; ++c)
    if (std::isnan(z.data[c])) r.depth.data[c] = std::nanf("");
  auto fill_flat = [&](const Basin& bs, double level) {
    for (std::size_t i = bs.first; i < bs.end; ++i) {
      const std::size_t c = order[i];
      const double d = std::max(0.0, level - z.data[c]);
      r.depth.data[c] = static_cast<float>(d);
      r.held_m3 += d * area;
    }
  };
  struct Task {
    int id;
    std::vector<std::pair<std::size_t, double>> inflow;
  };
  for (const int root : roots) {
    std::vector<Task> tasks{{root, {}}};
    while (!tasks.empty()) {
      Task t = std::move(tasks.back());
      tasks.pop_back();
      const Basin& bs = basin[static_cast<std::size_t>(t.id)];
      double total = bs.water;
      for (const auto& [cell, v] : t.inflow) total += v;
      if (bs.a < 0) {  // one cell: below its parent's join, its water stands on it
        if (total > 0) {
          fill_flat(bs, bs.level + total / area);
          ++r.lakes;
        }
        continue;
      }
      const Basin &a = basin[static_cast<std::size_t>(bs.a)], &b = basin[static_cast<std::size_t>(bs.b)];
      const double cap_a = a.capacity(bs.level, area), cap_b = b.capacity(bs.level, area);
      if (total >= cap_a + cap_b) {  // full at its join (a root: the closed domain holds it all)
        if (total > 0) {
          fill_flat(bs, (total / area + bs.sum_z) / bs.cells);
          ++r.lakes;
        }
        continue;
      }
      Task ta{bs.a, {}}, tb{bs.b, {}};
      double in_a = a.water, in_b = b.water;
      for (const auto& f : t.inflow) {
        if (holds(a, f.first)) {
          ta.inflow.push_back(f);
          in_a += f.second;
        } else {
          tb.inflow.push_back(f);
          in_b += f.second;
        }
      }
      // One side beyond its share at the join: it stands at the join, and the rest runs over it.
      if (in_a > cap_a) {
        fill_flat(a, bs.level);
        r.lakes += cap_a > 0;
        tb.inflow.push_back({bs.enter_b, in_a - cap_a});
        tasks.push_back(std::move(tb));
      } else if (in_b > cap_b) {
        fill_flat(b, bs.level);
        r.lakes += cap_b > 0;
        ta.inflow.push_back({bs.enter_a, in_b - cap_b});
        tasks.push_back(std::move(ta));
      } else {
        tasks.push_back(std::move(ta));
        tasks.push_back(std::move(tb));
      }
    }
  }
  return r;
}

core::Grid<float> spread_evenly(const core::Grid<float>& z, double volume_m3, double area) {
  std::size_t cells = 0;
  for (const float v : z.data) cells += !std::isnan(v);
  core::Grid<float> water(z.nx, z.ny, 0.0f);
  if (cells == 0) return water;
  const auto depth = static_cast<float>(volume_m3 / (static_cast<double>(cells) * area));
  for (std::size_t c = 0; c < z.data.size(); ++c)
    if (!std::isnan(z.data[c])) water.data[c] = depth;
  return water;
}

}  // namespace rainflood::validation
