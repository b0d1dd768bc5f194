#pragma once
// CSV replay of a motion-capture recording. Columns: t_s, pen_x, pen_y, pen_z (m) required;
// pen_valid (0/1), trunk_deg, shoulder_deg, elbow_deg optional. Rows paced in real time (or as
// fast as asked), timestamps rebased to the wall clock at the first frame.
#include <vector>

#include "mocap/mocap_source.hpp"

namespace ceac::hw::mocap {

struct CsvReplayOptions {
  bool realtime = true;  ///< pace rows by t_s; false = as fast as next() is called
  bool loop = false;     ///< start over at the end
};

class CsvReplaySource : public MocapSource {
 public:
  /// Loads the whole file; throws util::CsvError (file:line:col) on a bad file.
  explicit CsvReplaySource(const std::string& file, CsvReplayOptions options = {});

  std::optional<MocapSample> next(double timeout_s) override;
  bool finished() const override { return !options_.loop && index_ >= rows_.size(); }
  std::string id() const override { return "replay"; }
  size_t size() const { return rows_.size(); }

 private:
  struct Row {
    double t_s;
    MocapSample sample;
  };
  std::vector<Row> rows_;
  CsvReplayOptions options_;
  size_t index_ = 0;
  uint64_t frame_ = 0;
  int64_t base_wall_ns_ = 0, base_mono_ns_ = 0;
  double base_t_s_ = 0.0;
  double lap_offset_s_ = 0.0;  ///< file time added for the laps played (--loop)
};

}  // namespace ceac::hw::mocap
