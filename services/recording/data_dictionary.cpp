#include "recording/data_dictionary.hpp"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace ceac::recording {

namespace {

using Json = nlohmann::ordered_json;

struct Column {
  const char* name;
  const char* unit;  // "" = none
  const char* meaning;
};

// Trial CSV (trials/<trial_id>.csv): the trial format of docs/analysis.md, plus extras.
const Column kTrialColumns[] = {
    {"t", "s", "time since trial_start (the frame's capture time minus the trial_start event's)"},
    {"pen_x", "m", "pen tip in the task frame, x on the screen surface (right)"},
    {"pen_y", "m", "pen tip in the task frame, y on the screen surface (up)"},
    {"pen_z", "m", "pen tip height off the screen surface (0 = touching)"},
    {"trunk_deg", "deg",
     "trunk flexion measured by motion capture (MocapFrame.trunk_deg), + forward, absolute "
     "(not relative to the calibration posture)"},
    {"shoulder_deg", "deg", "shoulder flexion from motion capture"},
    {"elbow_deg", "deg", "elbow flexion from motion capture, 0 = straight"},
    {"target", "", "reaching: the cued target 1..9 (TaskState.active_target); 0 for drawing"},
    {"elbow_active", "", "1 if the controller's commanded velocity was non-zero (motor moving)"},
    {"phi_deg", "deg",
     "trunk angle the controller used (ControllerState.phi_deg): from the VIVE tracker, relative "
     "to the calibration posture, + forward; differs from trunk_deg by the calibration offset"},
    {"phi_ref_deg", "deg", "the controller's reference posture (dynamic for CEAC, fixed for CCC)"},
    {"omega_deg_s", "deg/s", "commanded elbow EXTENSION velocity after limits (+ extends)"},
    {"in_zone", "", "drawing: 1 if the pen tip was inside the tolerance zone (TaskState.in_zone)"},
    {"controller_input_fresh", "",
     "extension: 1 if the controller ran on a fresh, valid trunk sample at this row (latest "
     "ControllerState.status running, or locked by request); 0 if its loop had stopped on its "
     "input or elbow (stopped_no_input: tracker dropout or link cut, no sample within the input "
     "deadline; stopped_invalid; fault), or if that state is older than 0.1 s (the recording "
     "lost the controller); empty if no controller state was recorded. During a 0 stretch "
     "phi_deg holds the last sample the controller used"},
};

const Column kIndexColumns[] = {
    {"trial_id", "", "unique, stable trial id, e.g. prosthesis-drawing-large-MEDIUM-2"},
    {"participant", "", "participant id"},
    {"arm", "", "natural | prosthesis (the paper's two arm conditions)"},
    {"task", "", "drawing | reaching"},
    {"block", "", "training | drawing | reaching_practice | reaching"},
    {"size", "", "drawing: large | small"},
    {"speed", "", "drawing: SLOW | MEDIUM | FAST (the speed instruction shown)"},
    {"repetition", "", "1-based within its condition"},
    {"path", "", "drawing: the path file, relative to this directory (copied to paths/)"},
    {"layout", "", "reaching: the layout file, relative to this directory (copied to layouts/)"},
    {"attempt", "", "runs of this trial started so far (a redo or a resume counts)"},
    {"completion_time_s", "s",
     "the TASK SERVER's completion time (trial_end event): its own detection of start and end; "
     "the analysis' completion time is metrics.csv completion_time_s of `ceac report`"},
    {"samples", "", "rows in the trial CSV"},
    {"start_ns", "ns", "trial_start event source time, wall clock since the Unix epoch"},
    {"end_ns", "ns", "trial_end event source time, wall clock since the Unix epoch"},
    {"controller_mode", "",
     "mode the controller REPORTED in use during the trial (ControllerState.mode): ceac, ccc, "
     "locked; empty if no controller state was recorded"},
    {"controller_deadzone_deg", "deg", "zeta in use (reported)"},
    {"controller_cutoff_hz", "Hz", "f_c in use (reported)"},
    {"controller_gain_per_s", "1/s", "lambda in use (reported)"},
    {"controller_changed", "", "1 if the reported mode / parameters changed during the trial"},
    {"recording_gap", "",
     "1 if the logger (re)started during the trial: samples are missing (see export.json)"},
    {"task_server_completion_time_s", "s", "same value as completion_time_s, named for its source"},
    {"stream_gaps", "",
     "gaps of the trial's input streams (tracker, controller, elbow, motion capture, logger) "
     "that overlap it: a link or service outage; 0 = none (list: export.json "
     "trials[].stream_gaps, all gaps: recording.db table `gaps`)"},
};

// export.json: the fields that describe what the participant saw (display, screen calibration).
const Column kExportFields[] = {
    {"display", "",
     "ceac-task's display (from its heartbeats in the recording: contracts::task_heartbeat); "
     "null if not recorded, with display_absent_reason"},
    {"display.source", "", "where the facts come from (ceac-task's heartbeats)"},
    {"display.width_px", "px", "width of the participant's screen image"},
    {"display.height_px", "px", "height of the participant's screen image"},
    {"display.px_per_m", "px/m",
     "screen scale: pixels per metre on the screen surface (task frame metres to pixels)"},
    {"display.width_m", "m", "width_px / px_per_m: the image's width on the screen"},
    {"display.height_m", "m", "height_px / px_per_m"},
    {"display.headless", "", "true: no window (the image only went to the record, a simulation)"},
    {"display.fullscreen", "", "true: a full-screen window on the lab's display"},
    {"display.vsync", "", "true: the window presented at the display's refresh (false headless)"},
    {"display.heartbeats", "", "ceac-task heartbeats recorded with the setting given"},
    {"display.settings_seen", "",
     "distinct settings in ceac-task's heartbeats (> 1: it was restarted with another "
     "configuration; the one of most heartbeats is given)"},
    {"screen_calibration", "",
     "the mocap -> screen calibration: the one ceac-task applied (its heartbeats), else the "
     "procedure's record in the session folder (screen_calibration.json); null if neither, with "
     "screen_calibration_absent_reason"},
    {"screen_calibration.source", "",
     "where the facts come from: ceac-task's heartbeats or screen_calibration.json"},
    {"screen_calibration.applied_by_task_server", "",
     "true: ceac-task applied it to every pen frame; false: it applied none; null: unknown"},
    {"screen_calibration.accepted", "", "the fit passed its limits (RMS residual, points, spread)"},
    {"screen_calibration.points", "", "screen points touched with the pen"},
    {"screen_calibration.rms_residual_m", "m", "RMS distance fitted -> known point"},
    {"screen_calibration.max_residual_m", "m", "the worst point's distance"},
    {"screen_calibration.source_file", "",
     "the record it was read from, relative to the session folder (null: from the heartbeats)"},
    {"screen_calibration.session_record", "",
     "the content of the session folder's screen_calibration.json (the procedure's record: "
     "accepted, points, residuals, points_file, reason), null if there is none"},
};

// tlx.csv: the NASA-TLX after each arm condition (protocol `workload`, docs/protocol.md).
const Column kTlxColumns[] = {
    {"participant", "", "participant id"},
    {"arm", "", "natural | prosthesis: the arm condition the questionnaire was about"},
    {"status", "",
     "rated | skipped (no questionnaire: the operator typed skip, or an unattended session) | "
     "quit (stopped in the questionnaire, never completed); scores only when rated"},
    {"time_utc", "", "ISO 8601 UTC when the questionnaire ended"},
    {"mental", "0-100", "mental demand rating, steps of 5 (0 very low, 100 very high)"},
    {"physical", "0-100", "physical demand rating, steps of 5"},
    {"temporal", "0-100", "temporal demand (pace) rating, steps of 5"},
    {"performance", "0-100",
     "performance rating, steps of 5 (0 perfect, 100 failure: high = high workload)"},
    {"effort", "0-100", "effort rating, steps of 5"},
    {"frustration", "0-100", "frustration rating, steps of 5"},
    {"weight_mental", "0-5",
     "times mental demand was chosen in the 15 pairwise comparisons (weights sum to 15); empty "
     "if the protocol asked no weights"},
    {"weight_physical", "0-5", "as weight_mental, for physical demand"},
    {"weight_temporal", "0-5", "as weight_mental, for temporal demand"},
    {"weight_performance", "0-5", "as weight_mental, for performance"},
    {"weight_effort", "0-5", "as weight_mental, for effort"},
    {"weight_frustration", "0-5", "as weight_mental, for frustration"},
    {"raw_score", "0-100", "Raw TLX: the mean of the six ratings"},
    {"weighted_score", "0-100",
     "weighted TLX: sum(weight x rating) / 15; empty if the protocol asked no weights"},
    {"reason", "", "skipped / quit: why (commas replaced by ';')"},
};

Json columns(const Column* begin, const Column* end) {
  Json list = Json::array();
  for (const Column* c = begin; c != end; ++c)
    list.push_back({{"name", c->name}, {"unit", c->unit}, {"meaning", c->meaning}});
  return list;
}

Json dictionary() {
  return {
      {"format", "ceac export data dictionary, version 1"},
      {"conventions",
       {"times: s from trial_start; names ending in _ns: ns since the Unix epoch (wall clock)",
        "units are in the column names (_deg, _m, _s, _hz, _per_s) and here",
        "angles in degrees; flexion positive; trunk + forward",
        "the elbow velocity is an EXTENSION velocity (+ extends), as in the paper",
        "task frame: origin at the screen centre, x right, y up, z off the surface (m)",
        "empty cell = no value (e.g. no controller state recorded)"}},
      {"files",
       {{{"file", "trials.csv"},
         {"what", "one row per completed trial"},
         {"columns", columns(std::begin(kIndexColumns), std::end(kIndexColumns))}},
        {{"file", "trials/<trial_id>.csv"},
         {"what", "one row per motion-capture frame of the trial (60 Hz in the lab)"},
         {"columns", columns(std::begin(kTrialColumns), std::end(kTrialColumns))}},
        {{"file", "tlx.csv"},
         {"what",
          "the NASA-TLX workload questionnaire, one row per participant and arm condition (only "
          "when the protocol asked it: `workload: {tlx: true}`); from tlx.jsonl, which keeps "
          "every attempt"},
         {"columns", columns(std::begin(kTlxColumns), std::end(kTlxColumns))}},
        {{"file", "export.json"},
         {"what",
          "session metadata: software version and commit, participant, conditions, per-trial "
          "controller in use, recording gaps, trials not exported (aborted, skipped, killed, "
          "never started) with reasons, the display and screen calibration, warnings"},
         {"columns", columns(std::begin(kExportFields), std::end(kExportFields))}},
        {{"file", "paths/, layouts/"}, {"what", "the drawing paths and reaching layouts used"}},
        {{"file", "recording.db"},
         {"what",
          "every DDS sample (SQLite); `ceac dump` writes it as JSON lines / CSV with every field "
          "by name; the IDL of every type is in its table `idl`; silences of periodic streams "
          "(link or service outages) and logger restarts are in its table `gaps` "
          "(`ceac dump --table gaps`)"}}}}};
}

void write(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p);
  out << text;
  if (!out) throw std::runtime_error("cannot write '" + p.string() + "'");
}

}  // namespace

std::string data_dictionary_json() { return dictionary().dump(2) + "\n"; }

void write_data_dictionary(const std::string& dir) {
  const Json d = dictionary();
  write(std::filesystem::path(dir) / "data_dictionary.json", data_dictionary_json());
  std::string md = "# Data dictionary (ceac export)\n\nConventions:\n\n";
  for (const auto& c : d["conventions"]) md += "- " + c.get<std::string>() + "\n";
  for (const auto& f : d["files"]) {
    md += "\n## " + f["file"].get<std::string>() + "\n\n" + f["what"].get<std::string>() + ".\n";
    if (!f.contains("columns")) continue;
    md += "\n| column | unit | meaning |\n|---|---|---|\n";
    for (const auto& c : f["columns"])
      md += "| `" + c["name"].get<std::string>() + "` | " + c["unit"].get<std::string>() + " | " +
            c["meaning"].get<std::string>() + " |\n";
  }
  write(std::filesystem::path(dir) / "data_dictionary.md", md);
}

}  // namespace ceac::recording
