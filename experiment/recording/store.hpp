#pragma once
// The recording store: one SQLite database per session (WAL mode), samples stored as the
// serialized CDR payload of their topic so any topic can be decoded and replayed later.
// Pure SQLite, no DDS: the logger, `ceac play`, `ceac export` and the benchmark share it.
// Schema: docs/recording.md.
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "recording/gaps.hpp"

struct sqlite3;
struct sqlite3_stmt;

namespace ceac::recording {

class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

constexpr int kSchemaVersion = 1;

/// One recorded sample.
struct Record {
  int64_t topic_id = 0;          ///< topics.id
  int64_t source_ns = 0;         ///< DDS source timestamp (writer's wall clock, ns since epoch)
  int64_t receipt_ns = 0;        ///< when the logger took the sample (wall clock, ns)
  std::string writer_guid;       ///< writer GUID, 32 hex digits (prefix + entity id)
  int64_t seq = 0;               ///< the writer's sequence number of the sample
  std::vector<uint8_t> payload;  ///< serialized sample with its CDR encapsulation header
};

struct TopicRow {
  int64_t id = 0;
  std::string name;
  std::string type;
};

/// One IDL file the recorded types come from (table `idl`): a recording explains itself without
/// the repository (docs/recording.md "Self-describing").
struct IdlRow {
  std::string file;   ///< e.g. "Mocap.idl"
  std::string types;  ///< the fully qualified struct names it defines, comma-separated
  std::string text;   ///< the IDL source as compiled into the recording software
};

/// One run of a logger on this database (table `logger_runs`): a restart inside a trial leaves a
/// gap that the export flags.
struct LoggerRun {
  int64_t id = 0;
  int64_t start_ns = 0;  ///< wall clock when the logger opened the database (ns since epoch)
  int64_t stop_ns = 0;   ///< wall clock of its clean stop; 0 = it never stopped cleanly
  std::string software_version;
};

/// Result of writing one batch.
struct BatchResult {
  bool ok = true;
  uint64_t inserted = 0;    ///< new rows committed
  uint64_t duplicates = 0;  ///< (topic, writer, seq) already stored, e.g. transient-local re-sends
  std::string error;        ///< SQLite's message when !ok (nothing of the batch committed)
};

/// Writer side. Opening creates the file and the schema if needed.
class StoreWriter {
 public:
  /// Throws StoreError naming the path if the file cannot be created or is not a recording.
  explicit StoreWriter(const std::string& path);
  ~StoreWriter();
  StoreWriter(const StoreWriter&) = delete;
  StoreWriter& operator=(const StoreWriter&) = delete;

  /// The id of topic `name` (type `type`), inserting it on first use. Throws StoreError.
  int64_t topic_id(const std::string& name, const std::string& type);
  /// Sets meta[key] = value (own transaction). Throws StoreError.
  void set_meta(const std::string& key, const std::string& value);
  /// Stores (or replaces) the IDL text of `file`. Throws StoreError.
  void set_idl(const IdlRow& row);
  /// A logger run begins at `start_ns`; returns its id. If an earlier run exists, the time
  /// nothing was recorded (its clean stop, or its last sample when it died, to `start_ns`) is
  /// stored as a gap of kind "logger". Throws StoreError.
  int64_t begin_logger_run(int64_t start_ns, const std::string& software_version);
  /// The run ends cleanly at `stop_ns`. Throws StoreError.
  void end_logger_run(int64_t run_id, int64_t stop_ns);
  /// Stores gap records (table `gaps`) in one transaction. Throws StoreError.
  void add_gaps(const std::vector<GapRecord>& gaps);
  /// Inserts all records in one transaction; on error rolls back and reports (never throws).
  BatchResult write_batch(const std::vector<Record>& records);
  const std::string& path() const { return path_; }
  /// Caps the database at `pages` pages (PRAGMA max_page_count): writes beyond fail with
  /// SQLITE_FULL, exactly like a full disk. For tests of the full-disk path; 0 = no cap.
  void limit_pages(uint64_t pages);

 private:
  void exec(const char* sql);
  std::string path_;
  sqlite3* db_ = nullptr;
  sqlite3_stmt* insert_ = nullptr;
};

struct SampleQuery {
  std::vector<std::string> topics;                      ///< topic names; empty = all
  std::optional<int64_t> from_source_ns, to_source_ns;  ///< inclusive bounds on source_ns
  bool order_by_receipt = true;                         ///< else by source_ns (ties by id)
};

/// Read side (read-only; safe while a logger is writing, thanks to WAL).
class StoreReader {
 public:
  explicit StoreReader(const std::string& path);  ///< throws StoreError
  ~StoreReader();
  StoreReader(const StoreReader&) = delete;
  StoreReader& operator=(const StoreReader&) = delete;

  std::vector<TopicRow> topics() const;
  std::map<std::string, std::string> meta() const;
  /// The IDL files stored in the recording; empty for recordings made before the table existed.
  std::vector<IdlRow> idl() const;
  /// Logger runs in order of start; empty for recordings made before the table existed.
  std::vector<LoggerRun> logger_runs() const;
  /// Gap records in order of start; empty for recordings made before the table existed.
  std::vector<GapRecord> gaps() const;
  uint64_t count(const std::string& topic = {}) const;  ///< samples (of one topic, or all)
  /// Calls `f(topic, record)` for every matching sample, in order; stops when f returns false.
  void for_each(const SampleQuery& query,
                const std::function<bool(const TopicRow&, const Record&)>& f) const;
  /// PRAGMA integrity_check result ("ok" when sound).
  std::string integrity_check() const;

 private:
  bool has_table(const char* name) const;
  sqlite3* db_ = nullptr;
  std::string path_;
};

/// DIR/recording.db when `path` is a directory, else `path` itself.
std::string resolve_db_path(const std::string& session_or_db);

/// Formats 16 GUID bytes as 32 lowercase hex digits.
std::string guid_hex(const uint8_t* bytes16);

}  // namespace ceac::recording
