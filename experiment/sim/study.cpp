#include "sim/study.hpp"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "tasks/geometry.hpp"
#include "tasks/reaching.hpp"

namespace ceac::sim {

namespace fs = std::filesystem;

namespace {
void write_text(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error(file.string() + ": cannot write");
}

// The export's trial format: the analysis columns, then elbow_active, phi_deg, phi_ref_deg,
// omega_deg_s, in_zone and the extension controller_input_fresh (docs/recording.md). in_zone is
// left empty (no task server state); the twin's controller never loses its input: 1.
void write_export_trial(const fs::path& file, const SessionTrial& t) {
  std::ofstream out(file, std::ios::binary);
  if (!out) throw std::runtime_error(file.string() + ": cannot write");
  out << "t,pen_x,pen_y,pen_z,trunk_deg,shoulder_deg,elbow_deg,target,elbow_active,phi_deg,"
         "phi_ref_deg,omega_deg_s,in_zone,controller_input_fresh\n";
  const bool prosthesis = t.arm == "prosthesis";
  char line[320];
  for (const TrialRow& r : t.result.rows) {
    if (prosthesis)
      std::snprintf(line, sizeof line,
                    "%.4f,%.6f,%.6f,%.6f,%.4f,%.4f,%.4f,%d,%d,%.4f,%.4f,%.4f,,1\n", r.t_s,
                    r.pen_m.x(), r.pen_m.y(), r.pen_m.z(), r.trunk_deg, r.shoulder_deg, r.elbow_deg,
                    r.target, r.elbow_active ? 1 : 0, r.phi_deg, r.phi_ref_deg, r.omega_deg_s);
    else  // no controller in the natural condition: its columns are empty, as in an export
      std::snprintf(line, sizeof line, "%.4f,%.6f,%.6f,%.6f,%.4f,%.4f,%.4f,%d,0,,,,,\n", r.t_s,
                    r.pen_m.x(), r.pen_m.y(), r.pen_m.z(), r.trunk_deg, r.shoulder_deg, r.elbow_deg,
                    r.target);
    out << line;
  }
  if (!out) throw std::runtime_error(file.string() + ": write failed");
}
}  // namespace

void write_session(const std::string& dir_text, const SessionInfo& info,
                   const std::vector<SessionTrial>& trials) {
  const fs::path dir(dir_text);
  fs::create_directories(dir / "trials");
  nlohmann::ordered_json session = {
      {"session_id", info.session_id},
      {"participant", info.participant},
      {"stature_m", info.stature_m},
      {"generated_by", "ceac simulate study (the digital twin; not a recording)"},
      {"simulated", true},
      {"seed", info.seed},
      {"controller",
       {{"mode", control::to_string(info.law)},
        {"deadzone_deg", info.law_params.deadzone_deg},
        {"cutoff_hz", info.law_params.cutoff_hz},
        {"gain_per_s", info.law_params.gain_per_s}}},
      {"user", nlohmann::json::parse(info.user_json)}};
  write_text(dir / "session.json", session.dump(2) + "\n");
  std::string index =
      "trial_id,participant,arm,task,block,size,speed,repetition,path,layout,attempt,"
      "completion_time_s,samples,start_ns,end_ns\n";
  for (const SessionTrial& t : trials) {
    write_export_trial(dir / "trials" / (t.trial_id + ".csv"), t);
    std::string path_rel;
    if (!t.path_file.empty()) {
      fs::create_directories(dir / "paths");
      const fs::path dst = dir / "paths" / fs::path(t.path_file).filename();
      if (!fs::exists(dst)) fs::copy_file(t.path_file, dst);
      path_rel = "paths/" + fs::path(t.path_file).filename().string();
    }
    // The layout is copied too, as `ceac export` copies it: the session names its targets.
    std::string layout_rel;
    if (t.task == "reaching" && !t.layout_file.empty()) {
      fs::create_directories(dir / "layouts");
      const fs::path dst = dir / "layouts" / fs::path(t.layout_file).filename();
      if (!fs::exists(dst)) fs::copy_file(t.layout_file, dst);
      layout_rel = "layouts/" + fs::path(t.layout_file).filename().string();
    }
    char ct[32] = "";
    if (t.result.completed) std::snprintf(ct, sizeof ct, "%.3f", t.result.completion_time_s);
    index += t.trial_id + "," + info.participant + "," + t.arm + "," + t.task + "," + t.arm + "," +
             t.size + "," + t.speed + "," + std::to_string(t.repetition) + "," + path_rel + "," +
             layout_rel + ",1," + ct + "," + std::to_string(t.result.rows.size()) + ",0," +
             std::to_string(static_cast<int64_t>(t.result.duration_s * 1e9)) + "\n";
  }
  write_text(dir / "trials.csv", index);
}

std::vector<SessionTrial> run_protocol(const ParticipantConfig& base, const ProtocolFiles& files,
                                       int repetitions, int reaching_rounds,
                                       const SpeedTable& speeds) {
  const std::string arm = base.arm == ArmCondition::kNatural ? "natural" : "prosthesis";
  const std::vector<Eigen::Vector2d> paths[2] = {tasks::load_path(files.path_large).points,
                                                 tasks::load_path(files.path_small).points};
  std::vector<Eigen::Vector3d> targets;
  for (const tasks::Target& t : tasks::load_layout(files.layout).targets)
    targets.push_back(t.centre_m());
  std::vector<SessionTrial> out;
  uint64_t n = 0;
  for (int size = 0; size < 2; ++size)
    for (Speed speed : {Speed::kSlow, Speed::kMedium, Speed::kFast})
      for (int rep = 1; rep <= repetitions; ++rep) {
        ParticipantConfig c = base;
        c.seed = base.seed * 1000 + n++;
        SimulatedParticipant p(c);
        TrialSpec spec;
        spec.path = paths[size];
        spec.speed_m_s = speeds.of(speed);
        SessionTrial t;
        t.size = size == 0 ? "large" : "small";
        t.speed = to_string(speed);
        t.trial_id = arm + "_drawing_" + t.size + "_" + t.speed + "_" + std::to_string(rep);
        t.arm = arm;
        t.task = "drawing";
        t.repetition = rep;
        t.path_file = size == 0 ? files.path_large : files.path_small;
        t.result = run_trial(p, spec);
        out.push_back(std::move(t));
      }
  for (int round = 1; round <= reaching_rounds; ++round) {
    ParticipantConfig c = base;
    c.seed = base.seed * 1000 + n++;
    SimulatedParticipant p(c);
    SessionTrial t;
    t.trial_id = arm + "_reaching_" + std::to_string(round);
    t.arm = arm;
    t.task = "reaching";
    t.repetition = round;
    t.layout_file = files.layout;
    t.result = run_trial(p, reaching_trial(targets));
    out.push_back(std::move(t));
  }
  return out;
}

StudyRun run_study(const Population& population, const StudyOptions& o,
                   const std::function<void(const DrawnParticipant&)>& on_participant) {
  // An earlier study's sessions left beside this one's (a run with fewer participants into the
  // same directory) would be read by `ceac report` as part of it.
  const fs::path sessions = fs::path(o.output) / "sessions";
  std::error_code ec;
  if (fs::exists(sessions, ec) && !fs::is_empty(sessions, ec))
    throw std::invalid_argument(sessions.string() +
                                " already holds sessions (an earlier study?): give another "
                                "--output, or remove that directory");
  std::mt19937_64 rng(o.seed);
  StudyRun run;
  for (int i = 1; i <= o.participants; ++i) {
    const DrawnParticipant d = draw_participant(population, rng, i, o.seed);
    ParticipantConfig c = d.config;
    std::vector<SessionTrial> trials;
    for (ArmCondition arm : o.arms) {
      c.arm = arm;
      auto t = run_protocol(c, o.files, o.repetitions, o.rounds, d.speeds);
      for (const auto& x : t) run.simulated_s += x.result.duration_s;
      trials.insert(trials.end(), std::make_move_iterator(t.begin()),
                    std::make_move_iterator(t.end()));
    }
    SessionInfo info;
    info.session_id = d.id + "-sim";
    info.participant = d.id;
    info.stature_m = c.stature_m;
    info.seed = c.seed;
    info.law_params = c.law_params;
    info.user_json = d.user_json;
    const std::string dir = (fs::path(o.output) / "sessions" / info.session_id).string();
    write_session(dir, info, trials);
    run.session_dirs.push_back(dir);
    if (on_participant) on_participant(d);
  }
  return run;
}

}  // namespace ceac::sim
