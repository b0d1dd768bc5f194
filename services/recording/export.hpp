#pragma once
// `ceac export`: a recorded session -> trials.csv, trials/<trial_id>.csv (the trial format of
// docs/analysis.md plus extras) and export.json (session metadata). Format: docs/recording.md.
#include <string>
#include <vector>

namespace ceac::recording {

struct ExportOptions {
  std::string session_dir;  ///< where trials.csv, trials/, paths/, export.json are written
  std::string db_path;      ///< recording; empty = SESSION_DIR/recording.db
  std::string source_dir;   ///< repository root that trial `path`s are relative to
  /// States (TaskState, ControllerState) this long before trial_start still count as "latest"
  /// for the first frames (s).
  double state_lookback_s = 2.0;
  /// A frame's own sample_time_ns is used for `t` unless it differs from its DDS source
  /// timestamp by more than this (another clock); then the source timestamp is used (s).
  double max_clock_offset_s = 10.0;
  /// A frame whose latest ControllerState is older than this gets controller_input_fresh 0
  /// (the controller publishes one every loop period, 5 ms; the input deadline is 56 ms) (s).
  double max_state_age_s = 0.1;
};

struct ExportedTrial {
  std::string trial_id;
  size_t rows = 0;
  size_t skipped_frames = 0;  ///< non-finite values or non-increasing time
};

struct ExportResult {
  std::vector<ExportedTrial> trials;
  std::vector<std::string> not_exported;  ///< trial ids aborted / skipped / never ended
  std::vector<std::string> warnings;
};

/// Throws StoreError / std::runtime_error naming the file on failure.
ExportResult export_session(const ExportOptions& options);

}  // namespace ceac::recording
