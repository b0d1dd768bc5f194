#pragma once
// Every field of every recorded type by its IDL name, in IDL order (`ceac dump`): one function
// per type, kept in step with idl/*.idl by a test that compares the names with the IDL text
// stored in the recording. Enumerations are written as their enumerator names.
#include <nlohmann/json.hpp>
#include <string>

#include "dds/topics.hpp"

namespace ceac::recording::fields {

using Json = nlohmann::ordered_json;

inline const char* name(msg::ControllerStatus s) {
  switch (s) {
    case msg::CONTROLLER_RUNNING:
      return "CONTROLLER_RUNNING";
    case msg::CONTROLLER_STOPPED_NO_INPUT:
      return "CONTROLLER_STOPPED_NO_INPUT";
    case msg::CONTROLLER_STOPPED_INVALID:
      return "CONTROLLER_STOPPED_INVALID";
    case msg::CONTROLLER_LOCKED:
      return "CONTROLLER_LOCKED";
    case msg::CONTROLLER_FAULT:
      return "CONTROLLER_FAULT";
  }
  return "UNKNOWN";
}

inline const char* name(msg::ServiceStatus s) {
  switch (s) {
    case msg::SERVICE_STARTING:
      return "SERVICE_STARTING";
    case msg::SERVICE_OK:
      return "SERVICE_OK";
    case msg::SERVICE_DEGRADED:
      return "SERVICE_DEGRADED";
    case msg::SERVICE_FAULT:
      return "SERVICE_FAULT";
    case msg::SERVICE_STOPPING:
      return "SERVICE_STOPPING";
  }
  return "UNKNOWN";
}

inline const char* name(msg::TaskPhase p) {
  switch (p) {
    case msg::TASK_IDLE:
      return "TASK_IDLE";
    case msg::TASK_LOADED:
      return "TASK_LOADED";
    case msg::TASK_WAITING:
      return "TASK_WAITING";
    case msg::TASK_RUNNING:
      return "TASK_RUNNING";
    case msg::TASK_FINISHED:
      return "TASK_FINISHED";
    case msg::TASK_ABORTED:
      return "TASK_ABORTED";
  }
  return "UNKNOWN";
}

template <typename A>
Json array(const A& a) {
  Json j = Json::array();
  for (const auto& v : a) j.push_back(v);
  return j;
}

inline Json to_json(const msg::TrackerPose& m) {
  return {{"source_id", m.source_id()},
          {"sequence_number", m.sequence_number()},
          {"sample_time_ns", m.sample_time_ns()},
          {"publish_time_ns", m.publish_time_ns()},
          {"device_time_s", m.device_time_s()},
          {"position_m", array(m.position_m())},
          {"orientation", array(m.orientation())},
          {"valid", m.valid()}};
}

inline Json to_json(const msg::TrunkAngle& m) {
  return {{"source_id", m.source_id()},
          {"sequence_number", m.sequence_number()},
          {"sample_time_ns", m.sample_time_ns()},
          {"publish_time_ns", m.publish_time_ns()},
          {"device_time_s", m.device_time_s()},
          {"phi_deg", m.phi_deg()},
          {"valid", m.valid()},
          {"calibration_id", m.calibration_id()}};
}

inline Json to_json(const msg::TrackerCommand& m) {
  return {{"request_id", m.request_id()}, {"action", m.action()}};
}

inline Json to_json(const msg::ElbowCommand& m) {
  return {{"sequence_number", m.sequence_number()},
          {"time_ns", m.time_ns()},
          {"input_sample_time_ns", m.input_sample_time_ns()},
          {"input_sequence_number", m.input_sequence_number()},
          {"extension_velocity_deg_s", m.extension_velocity_deg_s()},
          {"enabled", m.enabled()}};
}

inline Json to_json(const msg::ElbowState& m) {
  return {{"sequence_number", m.sequence_number()},
          {"time_ns", m.time_ns()},
          {"flexion_deg", m.flexion_deg()},
          {"extension_velocity_deg_s", m.extension_velocity_deg_s()},
          {"at_soft_limit", m.at_soft_limit()},
          {"fault", m.fault()},
          {"backend", m.backend()}};
}

inline Json to_json(const msg::ControllerParameters& m) {
  return {{"request_id", m.request_id()},
          {"mode", m.mode()},
          {"deadzone_deg", m.deadzone_deg()},
          {"cutoff_hz", m.cutoff_hz()},
          {"gain_per_s", m.gain_per_s()}};
}

inline Json to_json(const msg::ControllerState& m) {
  return {{"sequence_number", m.sequence_number()},
          {"time_ns", m.time_ns()},
          {"input_sample_time_ns", m.input_sample_time_ns()},
          {"input_sequence_number", m.input_sequence_number()},
          {"mode", m.mode()},
          {"status", name(m.status())},
          {"status_detail", m.status_detail()},
          {"phi_deg", m.phi_deg()},
          {"phi_ref_deg", m.phi_ref_deg()},
          {"phi_ref0_deg", m.phi_ref0_deg()},
          {"error_deg", m.error_deg()},
          {"omega_law_deg_s", m.omega_law_deg_s()},
          {"omega_command_deg_s", m.omega_command_deg_s()},
          {"reference_frozen", m.reference_frozen()},
          {"deadzone_deg", m.deadzone_deg()},
          {"cutoff_hz", m.cutoff_hz()},
          {"gain_per_s", m.gain_per_s()},
          {"parameters_request_id", m.parameters_request_id()},
          {"parameters_accepted", m.parameters_accepted()},
          {"parameters_message", m.parameters_message()}};
}

inline Json to_json(const msg::Counter& m) { return {{"name", m.name()}, {"value", m.value()}}; }

inline Json to_json(const msg::LoopStats& m) {
  return {{"iterations", m.iterations()},       {"period_target_s", m.period_target_s()},
          {"period_mean_s", m.period_mean_s()}, {"period_p99_s", m.period_p99_s()},
          {"period_max_s", m.period_max_s()},   {"overruns", m.overruns()}};
}

inline Json to_json(const msg::Heartbeat& m) {
  Json counters = Json::array();
  for (const auto& c : m.counters()) counters.push_back(to_json(c));
  return {{"service", m.service()},
          {"host", m.host()},
          {"pid", m.pid()},
          {"sequence_number", m.sequence_number()},
          {"wall_time_ns", m.wall_time_ns()},
          {"uptime_ns", m.uptime_ns()},
          {"status", name(m.status())},
          {"detail", m.detail()},
          {"counters", counters},
          {"loop", to_json(m.loop())}};
}

inline Json to_json(const msg::MocapFrame& m) {
  return {{"source_id", m.source_id()},
          {"frame", m.frame()},
          {"sample_time_ns", m.sample_time_ns()},
          {"publish_time_ns", m.publish_time_ns()},
          {"pen_m", array(m.pen_m())},
          {"pen_valid", m.pen_valid()},
          {"trunk_deg", m.trunk_deg()},
          {"shoulder_deg", m.shoulder_deg()},
          {"elbow_deg", m.elbow_deg()}};
}

inline Json to_json(const msg::TaskCommand& m) {
  return {{"request_id", m.request_id()},
          {"action", m.action()},
          {"trial_id", m.trial_id()},
          {"task", m.task()},
          {"path", m.path()},
          {"speed", m.speed()},
          {"zone_feedback", m.zone_feedback()}};
}

inline Json to_json(const msg::TaskState& m) {
  return {{"request_id", m.request_id()},
          {"time_ns", m.time_ns()},
          {"trial_id", m.trial_id()},
          {"task", m.task()},
          {"phase", name(m.phase())},
          {"elapsed_s", m.elapsed_s()},
          {"in_zone", m.in_zone()},
          {"distance_to_path_m", m.distance_to_path_m()},
          {"pen_down", m.pen_down()},
          {"active_target", m.active_target()},
          {"dwell_remaining_s", m.dwell_remaining_s()},
          {"event", m.event()}};
}

inline Json to_json(const msg::SessionEvent& m) {
  return {{"session_id", m.session_id()},
          {"time_ns", m.time_ns()},
          {"kind", m.kind()},
          {"trial_id", m.trial_id()},
          {"detail", m.detail()}};
}

inline Json to_json(const msg::TimeRequest& m) {
  return {
      {"requester", m.requester()}, {"sequence_number", m.sequence_number()}, {"t1_ns", m.t1_ns()}};
}

inline Json to_json(const msg::TimeResponse& m) {
  return {
      {"host", m.host()},   {"requester", m.requester()}, {"sequence_number", m.sequence_number()},
      {"t1_ns", m.t1_ns()}, {"t2_ns", m.t2_ns()},         {"t3_ns", m.t3_ns()}};
}

inline Json to_json(const msg::ClockOffset& m) {
  return {{"host", m.host()},
          {"reference_host", m.reference_host()},
          {"measured_time_ns", m.measured_time_ns()},
          {"offset_ns", m.offset_ns()},
          {"round_trip_ns", m.round_trip_ns()},
          {"samples", m.samples()}};
}

}  // namespace ceac::recording::fields
