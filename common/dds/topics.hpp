#pragma once
// The topic table of the platform: each topic's name, type and QoS, in one place.
// docs/topics.md is the human-readable copy of this file; keep both in step.
#include "Clock.h"
#include "ClockPubSubTypes.h"
#include "Controller.h"
#include "ControllerPubSubTypes.h"
#include "Elbow.h"
#include "ElbowPubSubTypes.h"
#include "Health.h"
#include "HealthPubSubTypes.h"
#include "Mocap.h"
#include "MocapPubSubTypes.h"
#include "Session.h"
#include "SessionPubSubTypes.h"
#include "Task.h"
#include "TaskPubSubTypes.h"
#include "Tracker.h"
#include "TrackerPubSubTypes.h"

namespace ceac::dds {

/// QoS of a topic, as the code applies it (an XML data_writer / data_reader profile named like the
/// topic overrides it).
struct TopicQos {
  bool reliable;         ///< RELIABLE, else BEST_EFFORT
  bool transient_local;  ///< TRANSIENT_LOCAL (late joiners get the last samples), else VOLATILE
  int history_depth;     ///< KEEP_LAST depth; 0 = KEEP_ALL
  double deadline_s;     ///< default deadline period (s); 0 = none
};

#define CEAC_TOPIC(Tag, Type, Name, ...)          \
  struct Tag {                                    \
    using type = ::ceac::msg::Type;               \
    using pubsub = ::ceac::msg::Type##PubSubType; \
    static constexpr const char* name = Name;     \
    static constexpr TopicQos qos{__VA_ARGS__};   \
  }

// Control path: best effort, latest sample wins (a late sample is worse than none); deadlines
// watch the loop (the controller's reader deadline is set from its config).
CEAC_TOPIC(TrackerPoseTopic, TrackerPose, "ceac/tracker/pose", false, false, 1, 0.0);
CEAC_TOPIC(TrunkAngleTopic, TrunkAngle, "ceac/trunk/angle", false, false, 1, 0.05);
CEAC_TOPIC(TrackerCommandTopic, TrackerCommand, "ceac/tracker/command", true, false, 10, 0.0);
CEAC_TOPIC(ElbowCommandTopic, ElbowCommand, "ceac/elbow/command", false, false, 1, 0.05);
CEAC_TOPIC(ElbowStateTopic, ElbowState, "ceac/elbow/state", false, false, 1, 0.05);
CEAC_TOPIC(ControllerStateTopic, ControllerState, "ceac/controller/state", false, false, 1, 0.05);
// Commands and events: reliable, nothing dropped; parameters are transient-local so a controller
// that restarts gets the last request.
CEAC_TOPIC(ControllerParametersTopic, ControllerParameters, "ceac/controller/parameters", true,
           true, 1, 0.0);
// Heartbeats keep 8 per service: a FAULT followed at once by an OK beat is not overwritten
// before a monitor reads it.
CEAC_TOPIC(HeartbeatTopic, Heartbeat, "ceac/health/heartbeat", true, false, 8, 1.5);
CEAC_TOPIC(MocapFrameTopic, MocapFrame, "ceac/mocap/frame", false, false, 1, 0.0);
CEAC_TOPIC(TaskCommandTopic, TaskCommand, "ceac/task/command", true, false, 16, 0.0);
CEAC_TOPIC(TaskStateTopic, TaskState, "ceac/task/state", true, false, 64, 0.0);
CEAC_TOPIC(SessionEventTopic, SessionEvent, "ceac/session/events", true, true, 64, 0.0);
// Clock probe: best effort (a retransmitted probe would measure the retransmission, not the
// link); the per-host estimates are reliable and transient-local for late monitors and loggers.
CEAC_TOPIC(TimeRequestTopic, TimeRequest, "ceac/clock/request", false, false, 4, 0.0);
CEAC_TOPIC(TimeResponseTopic, TimeResponse, "ceac/clock/response", false, false, 4, 0.0);
CEAC_TOPIC(ClockOffsetTopic, ClockOffset, "ceac/clock/offset", true, true, 1, 0.0);

#undef CEAC_TOPIC

}  // namespace ceac::dds
