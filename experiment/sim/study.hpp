#pragma once
// A simulated participant's session in the layout `ceac export` writes (session.json, trials.csv,
// trials/<trial_id>.csv, paths/), so that `ceac report` and `ceac whatif` read it as they read a
// recorded one (docs/simulation.md, "Simulated studies").
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "sim/offline.hpp"
#include "sim/population.hpp"

namespace ceac::sim {

/// One simulated trial with its description (the columns of the export's trials.csv).
struct SessionTrial {
  std::string trial_id;
  std::string arm;   ///< "natural" | "prosthesis"
  std::string task;  ///< "drawing" | "reaching"
  std::string size;  ///< drawing: "large" | "small"
  std::string speed;
  int repetition = 1;
  std::string path_file;    ///< drawing: the path CSV (copied to paths/)
  std::string layout_file;  ///< reaching: the layout CSV named in trials.csv
  TrialResult result;
};

struct SessionInfo {
  std::string session_id;
  std::string participant;
  double stature_m = 1.80;
  control::Mode law = control::Mode::kCeac;
  control::Parameters law_params;
  uint64_t seed = 1;
  std::string user_json = "{}";  ///< the simulated user's parameters, recorded in session.json
};

/// Writes the session directory (created). Throws std::runtime_error naming the file.
void write_session(const std::string& dir, const SessionInfo& info,
                   const std::vector<SessionTrial>& trials);

/// The paper's protocol for one participant and one arm: the drawing block (large then small
/// path, SLOW / MEDIUM / FAST, `repetitions` each) and `reaching_rounds` nine-target rounds.
struct ProtocolFiles {
  std::string path_large, path_small, layout;  ///< CSV files (task-library format)
};
/// `speeds`: the participant's own cruise speeds for the instructed SLOW / MEDIUM / FAST.
std::vector<SessionTrial> run_protocol(const ParticipantConfig& config, const ProtocolFiles& files,
                                       int repetitions = 4, int reaching_rounds = 3,
                                       const SpeedTable& speeds = {});

/// A simulated study: `participants` drawn from a population perform the protocol with each of
/// `arms` (CEAC with the paper's gains for the prosthesis); one session per participant in
/// `output`/sessions/<id>-sim.
struct StudyOptions {
  int participants = 12;
  int repetitions = 4;
  int rounds = 3;
  uint64_t seed = 1;
  std::vector<ArmCondition> arms{ArmCondition::kNatural, ArmCondition::kProsthesis};
  std::string output;
  ProtocolFiles files;
};
struct StudyRun {
  std::vector<std::string> session_dirs;
  double simulated_s = 0.0;  ///< simulated time of all trials
};
/// Throws std::runtime_error (files) / std::invalid_argument (parameters). `on_participant` is
/// called after each participant's session is written (progress).
StudyRun run_study(const Population& population, const StudyOptions& options,
                   const std::function<void(const DrawnParticipant&)>& on_participant = {});

}  // namespace ceac::sim
