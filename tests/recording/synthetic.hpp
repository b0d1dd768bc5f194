#pragma once
// Synthetic session samples shared by the recording tests.
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "contracts/contracts.hpp"
#include "dds/topics.hpp"

namespace ceac::test {

using K = contracts::SessionEventKind;

inline msg::SessionEvent trial_event(contracts::SessionEventKind kind, const std::string& trial_id,
                                     int64_t time_ns,
                                     nlohmann::json extra = nlohmann::json::object()) {
  nlohmann::json d = {{"trial_id", trial_id},
                      {"participant", "P01"},
                      {"arm", "prosthesis"},
                      {"task", "drawing"},
                      {"block", "drawing"},
                      {"size", "large"},
                      {"speed", "MEDIUM"},
                      {"repetition", 2},
                      {"path", "experiment/paths/experimental_large.csv"},
                      {"attempt", 1}};
  for (auto& [k, v] : extra.items()) d[k] = v;
  msg::SessionEvent e;
  e.session_id("S-P01");
  e.time_ns(time_ns);
  e.kind(contracts::to_string(kind));
  e.trial_id(trial_id);
  e.detail(d.dump());
  return e;
}

/// Frame i of a pen tracing a circle (radius 5 cm) in 4 s, 60 Hz-like spacing set by the caller.
inline msg::MocapFrame circle_frame(uint64_t i, int64_t time_ns, double n_per_turn = 240) {
  msg::MocapFrame f;
  f.source_id("sim");
  f.frame(i);
  f.sample_time_ns(time_ns);
  f.publish_time_ns(time_ns);
  const double a = 2 * M_PI * static_cast<double>(i) / n_per_turn;
  f.pen_m({0.2 + 0.05 * std::cos(a), 0.15 + 0.05 * std::sin(a), 0.0});
  f.pen_valid(true);
  f.trunk_deg(5 + std::sin(a));
  f.shoulder_deg(30 + 10 * std::sin(a));
  f.elbow_deg(60 + 20 * std::cos(a));
  return f;
}

inline msg::TaskState task_state(uint64_t i, int64_t time_ns, int32_t target) {
  msg::TaskState s;
  s.request_id(i);
  s.time_ns(time_ns);
  s.trial_id("t");
  s.task("drawing");
  s.phase(msg::TASK_RUNNING);
  s.in_zone(i % 2 == 0);
  s.active_target(target);
  return s;
}

inline msg::ControllerState controller_state(uint64_t i, int64_t time_ns, double omega) {
  msg::ControllerState s;
  s.sequence_number(i);
  s.time_ns(time_ns);
  s.mode("ceac");
  s.phi_deg(4.0);
  s.phi_ref_deg(2.0);
  s.omega_command_deg_s(omega);
  return s;
}

}  // namespace ceac::test
