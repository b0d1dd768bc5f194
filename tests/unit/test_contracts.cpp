// The contract words: every enum value has its wire string, the string is the IDL constant of
// the same name, and parsing gives the value back. Recorded sessions and the export are read by
// these strings, so a changed spelling must fail here.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <utility>
#include <vector>

#include "Session.h"
#include "Task.h"
#include "contracts/contracts.hpp"

namespace ceac::contracts {
namespace {

// Each list is in enum order and must name every value: the check below that the value after
// the last one has no spelling catches a value added to the enum but not here.
template <typename E, size_t N>
void expect_complete_and_round_trip(const E (&all)[N],
                                    const std::vector<std::pair<E, std::string>>& expected) {
  ASSERT_EQ(N, expected.size());
  std::set<std::string> seen;
  for (size_t i = 0; i < N; ++i) {
    SCOPED_TRACE(expected[i].second);
    EXPECT_EQ(static_cast<size_t>(all[i]), i) << "the value list is not in enum order";
    EXPECT_EQ(all[i], expected[i].first);
    EXPECT_EQ(to_string(all[i]), expected[i].second);
    EXPECT_TRUE(seen.insert(to_string(all[i])).second) << "two values spelled alike";
  }
  EXPECT_STREQ(to_string(static_cast<E>(N)), "?") << "a value is missing from the list";
}

TEST(Contracts, RunningDetailKeepsTheLastStopReason) {
  EXPECT_EQ(running_detail(""), "control running");
  EXPECT_EQ(running_detail("input stale: no trunk sample within 55.6 ms"),
            "control running; last stop: input stale: no trunk sample within 55.6 ms");
  EXPECT_EQ(last_stop_of(running_detail("elbow write failed: motor disabled")),
            "elbow write failed: motor disabled");
  EXPECT_FALSE(last_stop_of("control running"));
  EXPECT_FALSE(last_stop_of("control running; last stop: "));
  EXPECT_FALSE(last_stop_of("waiting for trunk input"));
}

TEST(Contracts, TaskActionsAreTheIdlWordsAndRoundTrip) {
  expect_complete_and_round_trip(kAllTaskActions, {{TaskAction::kLoad, msg::TASK_ACTION_LOAD},
                                                   {TaskAction::kStart, msg::TASK_ACTION_START},
                                                   {TaskAction::kAbort, msg::TASK_ACTION_ABORT}});
  for (TaskAction a : kAllTaskActions) EXPECT_EQ(parse_task_action(to_string(a)), a);
  EXPECT_EQ(parse_task_action("Load"), std::nullopt);
  EXPECT_EQ(parse_task_action(""), std::nullopt);
}

TEST(Contracts, TaskEventsAreTheIdlWordsAndRoundTrip) {
  expect_complete_and_round_trip(
      kAllTaskEvents, {{TaskEvent::kNone, ""},  // no IDL constant: fastddsgen 2 cannot emit ""
                       {TaskEvent::kLoaded, msg::TASK_EVENT_LOADED},
                       {TaskEvent::kStarted, msg::TASK_EVENT_STARTED},
                       {TaskEvent::kTargetAcquired, msg::TASK_EVENT_TARGET_ACQUIRED},
                       {TaskEvent::kFinished, msg::TASK_EVENT_FINISHED},
                       {TaskEvent::kAborted, msg::TASK_EVENT_ABORTED},
                       {TaskEvent::kRejected, msg::TASK_EVENT_REJECTED}});
  for (TaskEvent e : kAllTaskEvents) EXPECT_EQ(parse_task_event(to_string(e)), e);
  EXPECT_EQ(parse_task_event("done"), std::nullopt);
  EXPECT_TRUE(is("", TaskEvent::kNone));
  EXPECT_FALSE(is("finished", TaskEvent::kNone));
}

TEST(Contracts, SessionEventKindsAreTheIdlWordsAndRoundTrip) {
  using K = SessionEventKind;
  expect_complete_and_round_trip(kAllSessionEventKinds,
                                 {{K::kSessionStart, msg::SESSION_EVENT_SESSION_START},
                                  {K::kTrialLoad, msg::SESSION_EVENT_TRIAL_LOAD},
                                  {K::kTrialStart, msg::SESSION_EVENT_TRIAL_START},
                                  {K::kTrialEnd, msg::SESSION_EVENT_TRIAL_END},
                                  {K::kTrialAbort, msg::SESSION_EVENT_TRIAL_ABORT},
                                  {K::kTrialSkip, msg::SESSION_EVENT_TRIAL_SKIP},
                                  {K::kSessionEnd, msg::SESSION_EVENT_SESSION_END}});
  for (K k : kAllSessionEventKinds) EXPECT_EQ(parse_session_event_kind(to_string(k)), k);
  EXPECT_EQ(parse_session_event_kind("trial_begin"), std::nullopt);
}

}  // namespace
}  // namespace ceac::contracts
