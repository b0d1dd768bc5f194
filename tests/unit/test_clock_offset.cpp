// The NTP-style clock maths (common/clock): offset, round trip, the estimator's choice, the
// timeline that puts a host's timestamps on the reference clock.
#include <gtest/gtest.h>

#include <cstdlib>

#include "clock/clock_offset.hpp"

using namespace ceac::clock;

namespace {
constexpr int64_t kMs = 1'000'000;
constexpr int64_t kHour = 3600LL * 1000 * kMs;
constexpr int64_t kEpoch = 1'800'000'000LL * 1'000'000'000LL;  // a 2027 wall time

/// A probe at reference time t1: `up` ns to the host, `turnaround` there, `down` ns back; the
/// host's clock is `offset` ahead.
ProbeTimes probe(int64_t t1, int64_t offset, int64_t up, int64_t down, int64_t turnaround = 0) {
  ProbeTimes p;
  p.t1_ns = t1;
  p.t2_ns = t1 + up + offset;
  p.t3_ns = p.t2_ns + turnaround;
  p.t4_ns = t1 + up + turnaround + down;
  return p;
}
}  // namespace

TEST(ClockOffset, SymmetricLinkGivesTheExactOffsetAhead) {
  const ProbeTimes p = probe(kEpoch, 40 * kMs, 300'000, 300'000, 50'000);
  EXPECT_EQ(offset_ns(p), 40 * kMs);
  EXPECT_EQ(round_trip_ns(p), 600'000);
  EXPECT_TRUE(check(p).ok());
}

TEST(ClockOffset, AnHourBehindIsNegativeNotARoundTrip) {
  const ProbeTimes p = probe(kEpoch, -kHour, 200'000, 200'000, 10'000);
  EXPECT_EQ(offset_ns(p), -kHour);
  EXPECT_EQ(round_trip_ns(p), 400'000);
}

TEST(ClockOffset, AsymmetricLinkErrsByAtMostHalfTheRoundTrip) {
  const ProbeTimes p = probe(kEpoch, 5 * kMs, 3 * kMs, 200'000);
  const int64_t error = offset_ns(p) - 5 * kMs;
  EXPECT_NE(error, 0);
  EXPECT_LE(std::llabs(error), round_trip_ns(p) / 2);
}

TEST(ClockOffset, ImpossibleProbesAreRefused) {
  ProbeTimes p = probe(kEpoch, 0, 100, 100);
  p.t4_ns = p.t1_ns - 1;
  EXPECT_FALSE(check(p).ok());
  ProbeTimes q = probe(kEpoch, 0, 100, 100, 1000);
  std::swap(q.t2_ns, q.t3_ns);
  EXPECT_FALSE(check(q).ok());
  ProbeTimes missing;
  EXPECT_FALSE(check(missing).ok());
  OffsetEstimator e;
  EXPECT_FALSE(e.add(q).ok());
  EXPECT_EQ(e.refused(), 1u);
  EXPECT_FALSE(e.estimate().valid);
}

TEST(ClockOffset, EstimatorUsesTheShortestRoundTripOfItsWindow) {
  OffsetEstimator e(4);
  // Queueing on the way up makes the offset look larger; the quiet probe is the truth.
  e.add(probe(kEpoch, 40 * kMs, 8 * kMs, 200'000)).ok();
  e.add(probe(kEpoch + kMs * 1000, 40 * kMs, 200'000, 200'000)).ok();
  e.add(probe(kEpoch + kMs * 2000, 40 * kMs, 5 * kMs, 300'000)).ok();
  const OffsetEstimate est = e.estimate();
  ASSERT_TRUE(est.valid);
  EXPECT_EQ(est.offset_ns, 40 * kMs);
  EXPECT_EQ(est.round_trip_ns, 400'000);
  EXPECT_EQ(est.samples, 3u);
  EXPECT_NE(e.last().offset_ns, 40 * kMs);  // the latest probe was a queued one
}

TEST(ClockOffset, EstimatorForgetsProbesOutsideItsWindow) {
  OffsetEstimator e(2);
  e.add(probe(kEpoch, 0, 100'000, 100'000)).ok();  // the best, then pushed out
  e.add(probe(kEpoch + 1000 * kMs, 10 * kMs, kMs, kMs)).ok();
  e.add(probe(kEpoch + 2000 * kMs, 10 * kMs, kMs, kMs)).ok();
  EXPECT_EQ(e.estimate().offset_ns, 10 * kMs);
  EXPECT_EQ(e.estimate().samples, 2u);
}

TEST(ClockOffset, TimelinePutsHostTimesOnTheReferenceClock) {
  OffsetTimeline t;
  EXPECT_EQ(t.to_reference_ns(kEpoch), kEpoch);  // nothing measured: unchanged
  t.add(kEpoch + 1000 * kMs, 40 * kMs);
  t.add(kEpoch, 41 * kMs);  // out of order is fine
  // Before the first estimate: the first; after one, that one.
  EXPECT_EQ(t.to_reference_ns(kEpoch - 5000 * kMs), kEpoch - 5000 * kMs - 41 * kMs);
  EXPECT_EQ(t.to_reference_ns(kEpoch + 500 * kMs + 41 * kMs), kEpoch + 500 * kMs);
  EXPECT_EQ(t.to_reference_ns(kEpoch + 9000 * kMs), kEpoch + 9000 * kMs - 40 * kMs);
  EXPECT_EQ(t.range_ns(), std::make_pair(40 * kMs, 41 * kMs));
}

TEST(ClockOffset, TimelineFollowsAClockStep) {
  // The host's clock was an hour behind, then NTP stepped it right.
  OffsetTimeline t;
  t.add(kEpoch, -kHour);
  t.add(kEpoch + 10'000 * kMs, 0);
  EXPECT_EQ(t.to_reference_ns(kEpoch + 5000 * kMs - kHour), kEpoch + 5000 * kMs);
  EXPECT_EQ(t.to_reference_ns(kEpoch + 20'000 * kMs), kEpoch + 20'000 * kMs);
}

TEST(ClockOffset, DescribedInWordsWithItsDirection) {
  EXPECT_EQ(describe_offset(40 * kMs), "40.000 ms ahead");
  EXPECT_EQ(describe_offset(-kHour), "1 h 0 min 0.0 s behind");
  EXPECT_EQ(describe_offset(-2500 * kMs), "2.500 s behind");
  EXPECT_EQ(describe_offset(0), "0.000 ms ahead");
  EXPECT_EQ(describe_offset(-kHour + 20 * kMs), "1 h 0 min 0.0 s behind");  // not 59 min 60.0 s
  EXPECT_EQ(describe_offset(90'500 * kMs), "1 min 30.5 s ahead");
}

TEST(ClockOffset, ShiftedWallClockReadsAhead) {
  const WallClock system, ahead(40 * kMs);
  const int64_t a = system.now_ns();
  const int64_t b = ahead.now_ns();
  EXPECT_GE(b - a, 40 * kMs);
  EXPECT_LT(b - a, 40 * kMs + 1000 * kMs);
}
