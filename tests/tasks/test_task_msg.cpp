// The one tasks::Phase <-> msg::TaskPhase pair: every phase maps to a distinct wire phase and
// back to itself, in both directions.
#include <gtest/gtest.h>

#include <set>

#include "task_msg.hpp"

namespace ceac::tasks {
namespace {

TEST(TaskMsg, EveryPhaseRoundTripsToADistinctWirePhase) {
  const Phase all[] = {Phase::kIdle,    Phase::kLoaded,   Phase::kWaiting,
                       Phase::kRunning, Phase::kFinished, Phase::kAborted};
  const msg::TaskPhase wire[] = {msg::TASK_IDLE,    msg::TASK_LOADED,   msg::TASK_WAITING,
                                 msg::TASK_RUNNING, msg::TASK_FINISHED, msg::TASK_ABORTED};
  std::set<int> seen;
  for (size_t i = 0; i < std::size(all); ++i) {
    SCOPED_TRACE(phase_name(all[i]));
    EXPECT_EQ(to_msg(all[i]), wire[i]);
    EXPECT_EQ(from_msg(wire[i]), all[i]);
    EXPECT_EQ(from_msg(to_msg(all[i])), all[i]);
    EXPECT_TRUE(seen.insert(static_cast<int>(to_msg(all[i]))).second);
  }
  // Both enums have exactly these six values (the IDL enum counts from 0).
  EXPECT_EQ(static_cast<int>(msg::TASK_ABORTED), 5);
  EXPECT_EQ(static_cast<int>(Phase::kAborted), 5);
}

TEST(TaskMsg, AnUnknownWirePhaseIsIdle) {
  EXPECT_EQ(from_msg(static_cast<msg::TaskPhase>(42)), Phase::kIdle);
}

}  // namespace
}  // namespace ceac::tasks
