// The progress line's ETA (app/progress.hpp): it follows the run's recent speed, so a run that slows
// as its particles multiply is not promised an early end.
#include <gtest/gtest.h>

#include "app/progress.hpp"

using rainflood::app::RecentRate;

TEST(Progress, TheEtaFollowsTheRecentSpeedNotTheAverageSinceTheStart) {
  RecentRate rate(60.0);
  EXPECT_EQ(rate.speed(), 0.0) << "no speed before two samples";
  // 100 s of wall time at 10 simulated s per s (a storm's cheap start), then 100 s at 1 s per s.
  double sim = 0;
  for (int wall = 0; wall <= 200; wall += 5) {
    rate.add(wall, sim);
    sim += wall < 100 ? 50.0 : 5.0;
  }
  // The average since the start is 5.5; the last 60 s ran at 1.
  EXPECT_NEAR(rate.speed(), 1.0, 1e-12);
  // A window longer than the run is the whole run.
  RecentRate whole(1000.0);
  whole.add(0, 0);
  whole.add(100, 1000);
  whole.add(200, 1100);
  EXPECT_NEAR(whole.speed(), 5.5, 1e-12);
}
