#pragma once
// The study protocol (docs/protocol.md): a YAML file describing training, the drawing block, the
// reaching block and the two arm conditions, expanded for one participant into the ordered list of
// trials the session runner steps through. Pure: no DDS, no clock.
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ceac::protocol {

class ProtocolError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Controller parameters requested for an arm condition (ControllerParameters on DDS).
struct ControllerSettings {
  std::string mode = "ceac";  ///< "ceac", "ccc" or "locked"
  double deadzone_deg = 2.0;  ///< zeta (deg)
  double cutoff_hz = 0.1;     ///< f_c (Hz)
  double gain_per_s = 3.0;    ///< lambda (1/s)
};

/// Timed free practice on one file (training): the participant repeats it for duration_s.
struct TrainingItem {
  std::string task;         ///< "drawing" or "reaching"
  std::string path;         ///< as written in the protocol (relative to the root)
  double duration_s = 0.0;  ///< practice time on this item (s)
};

struct DrawingSize {
  std::string size;  ///< "large" or "small"
  std::string path;  ///< path file, as written in the protocol
};

struct Protocol {
  std::string name;         ///< protocol name (part of the session id)
  std::string description;  ///< free text
  std::string source;       ///< the file it was read from
  std::string root;         ///< absolute directory relative paths are resolved in

  /// Arm-condition order: "alternate" (by the participant number's parity) or "fixed".
  std::string arm_order_rule = "alternate";
  std::vector<std::string> first_arm_order{"natural", "prosthesis"};  ///< fixed order / odd numbers

  ControllerSettings prosthesis;                        ///< the prosthesis condition's controller
  ControllerSettings natural{"locked", 2.0, 0.1, 3.0};  ///< natural arm: elbow locked

  std::vector<std::string> training_arms{"natural", "prosthesis"};  ///< arms that get training
  std::string training_speed = "MEDIUM";  ///< speed shown during drawing practice ("" = none)
  bool training_zone_feedback = true;     ///< green / white feedback during practice
  std::vector<TrainingItem> training;     ///< in order; empty = no training

  std::vector<DrawingSize> drawing_sizes;   ///< in order (paper: large then small)
  std::vector<std::string> drawing_speeds;  ///< in order (paper: SLOW, MEDIUM, FAST)
  int drawing_repetitions = 4;              ///< per size x speed (consecutive)
  bool drawing_zone_feedback = true;        ///< feedback during recorded drawing trials

  std::string reaching_practice_layout;  ///< "" = no practice
  int reaching_practice_rounds = 0;
  std::string reaching_layout;  ///< "" = no reaching block
  int reaching_rounds = 0;

  double trial_timeout_s = 180.0;  ///< default time-out of an untimed trial (s)

  /// `workload: {tlx: true, weights: false}`: a NASA-TLX (protocol/tlx.hpp) on the operator's
  /// terminal after each arm condition; with `weights`, also the 15 pairwise comparisons.
  bool workload_tlx = false;
  bool workload_weights = false;

  /// The absolute file of a path as written in the protocol.
  std::string resolve(const std::string& path) const;
};

/// Reads and validates a protocol. Throws ProtocolError naming the file, the key and the reason
/// (unknown keys, bad speeds / sizes / modes, repetitions < 1, missing or unreadable path files).
Protocol load_protocol(const std::string& file);
/// Same from YAML text; `source` names it in errors, `dir` anchors a relative `root`.
Protocol parse_protocol(const std::string& yaml_text, const std::string& source,
                        const std::string& dir);

/// One trial of the expanded session (the keys of the SessionEvent detail, docs/protocol.md).
struct Trial {
  std::string id;      ///< unique and stable, e.g. "prosthesis-drawing-large-MEDIUM-2"
  std::string arm;     ///< "natural" | "prosthesis"
  std::string task;    ///< "drawing" | "reaching"
  std::string block;   ///< "training" | "drawing" | "reaching_practice" | "reaching"
  std::string size;    ///< "large" | "small" | ""
  std::string speed;   ///< "SLOW" | "MEDIUM" | "FAST" | ""
  int repetition = 1;  ///< 1-based within its condition
  std::string path;    ///< as written in the protocol (relative to the root)
  std::string file;    ///< absolute file sent to the task server
  bool zone_feedback = true;
  double duration_s = 0.0;  ///< > 0: timed free practice (training), else one run to "finished"
};

/// The participant's number: the trailing digits of the id ("P07" -> 7), nullopt if none.
std::optional<int> participant_number(const std::string& participant);

/// "natural,prosthesis" -> {"natural","prosthesis"}; throws ProtocolError unless it names both
/// arms.
std::vector<std::string> parse_arm_order(const std::string& text);

/// The arm order of this participant: `override_order` if given, else the protocol's rule
/// (alternate: odd numbers get first_arm_order, even ones the reverse). Throws ProtocolError if
/// the rule needs a number the id does not have.
std::vector<std::string> arm_order_for(const Protocol& protocol, const std::string& participant,
                                       const std::vector<std::string>& override_order = {});

/// The ordered trials: for each arm in `arm_order`: training (if that arm trains), drawing
/// (size-major, then speed, then repetition), reaching practice, reaching.
std::vector<Trial> expand(const Protocol& protocol, const std::vector<std::string>& arm_order);

/// The controller settings of an arm condition.
const ControllerSettings& controller_for(const Protocol& protocol, const std::string& arm);

}  // namespace ceac::protocol
