#pragma once
// The rain split over the ranks of a run (issue 22). Each rank steps its share of the drops
// (rain::share_of_drops): a drop's path depends only on its number in the run, the step and the height
// field, which is the same on every rank. Each rank's hits land in its own copy of the precipitation
// matrix; merge() adds every rank's new hits to every copy, so that after it all ranks hold the matrix a
// single rank would hold, and drain it alike. The deposits are integers, so the sum is exact and the
// order of the ranks does not matter: births, the flow and the balance are one rank's, bit for bit.
//
// Every call here is collective (parallel/comm.hpp): all ranks make it at the same point of the run.
#include <memory>

#include "parallel/comm.hpp"
#include "rain/rain_model.hpp"

namespace rainflood::rain {

class RainOverRanks {
public:
  /// @param comm the ranks; the rain model each rank passes in steps its share of the drops
  /// @param rain this rank's model, before its first step (its matrix, all zero, is the first merged one)
  RainOverRanks(std::shared_ptr<parallel::Comm> comm, RainModel& rain);

  /// Adds every rank's hits since the last merge (or settle) to every rank's matrix.
  void merge(RainModel& rain);
  /// Not collective: records the matrix as it stands after the ranks changed it alike (a drain, the
  /// soil's take), so that the next merge sends only new hits.
  void settle(RainModel& rain);
  /// The totals of the whole run's drops (hits, in flight, outside; the matrix as merged now).
  [[nodiscard]] RainTotals totals(RainModel& rain);
  /// The whole rain as one rank's state: every rank's drops in the run's order, the merged matrix, the
  /// summed counters (a checkpoint; merges first).
  [[nodiscard]] RainState save_state(RainModel& rain);
  /// This rank's part of a whole state (saved on any number of ranks, or on one).
  void restore_state(RainModel& rain, const RainState& whole);

private:
  std::shared_ptr<parallel::Comm> m_comm;
  PrecipitationMatrix m_merged;  ///< the matrix at the last merge or settle, the same on every rank
};

}  // namespace rainflood::rain
