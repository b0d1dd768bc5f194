#pragma once
// `ceac dump`: every recorded sample with every field by its IDL name, decoded with the generated
// types: JSON lines (all topics in one stream) or CSV (one table per topic). Format:
// docs/data-formats.md.
#include <cstdint>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "recording/store.hpp"

namespace ceac::recording {

struct DumpResult {
  std::map<std::string, uint64_t> samples;  ///< written, per topic
  uint64_t undecodable = 0;                 ///< payloads that did not decode (written as such)
  uint64_t unknown_topic = 0;  ///< samples of a topic this build has no type for (skipped)
};

/// The topic names this build can decode (the topic table).
std::vector<std::string> dumpable_topics();

/// One JSON object per line and sample, in source-time order: `topic`, `type`, `source_ns`,
/// `receipt_ns`, `writer_guid`, `seq`, `data` (every field; null if undecodable, with `error`).
/// `topics` empty = every recorded topic. Throws StoreError on a read failure.
DumpResult dump_jsonl(const StoreReader& store, const std::vector<std::string>& topics,
                      std::ostream& out);

/// The CSV columns of `topic`: source_ns, receipt_ns, writer_guid, seq, then every field
/// (nested structs as `outer.inner`, arrays as `name[i]`, sequences as one JSON cell).
/// Throws std::invalid_argument for a topic this build does not know.
std::vector<std::string> csv_columns(const std::string& topic);

/// One CSV table (header + one row per sample) of `topic`. Throws std::invalid_argument for an
/// unknown topic, StoreError on a read failure.
DumpResult dump_csv(const StoreReader& store, const std::string& topic, std::ostream& out);

/// The recording's tables other than samples that `ceac dump --table` writes: "gaps" (silences of
/// periodic streams, logger restarts) and "logger_runs".
std::vector<std::string> dumpable_tables();

/// One row per line of `table` (dumpable_tables()), as JSON lines (`csv` false) or as CSV with a
/// header; every column by its name. A recording made before the table existed has no rows.
/// Returns the rows written. Throws std::invalid_argument for another table.
uint64_t dump_table(const StoreReader& store, const std::string& table, bool csv,
                    std::ostream& out);

/// The file name of a topic's CSV table: "ceac/mocap/frame" -> "ceac_mocap_frame.csv".
std::string csv_file_name(const std::string& topic);

}  // namespace ceac::recording
