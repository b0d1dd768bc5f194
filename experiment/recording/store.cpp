#include "recording/store.hpp"

#include <sqlite3.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <optional>

namespace ceac::recording {

namespace {

const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL UNIQUE,
                                  type TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS samples(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL
                                   REFERENCES topics(id), source_ns INTEGER NOT NULL,
                                   receipt_ns INTEGER NOT NULL, writer_guid TEXT NOT NULL,
                                   seq INTEGER NOT NULL, payload BLOB NOT NULL);
CREATE UNIQUE INDEX IF NOT EXISTS samples_identity ON samples(topic_id, writer_guid, seq);
CREATE TABLE IF NOT EXISTS idl(file TEXT PRIMARY KEY, types TEXT NOT NULL, text TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS logger_runs(id INTEGER PRIMARY KEY, start_ns INTEGER NOT NULL,
                                       stop_ns INTEGER NOT NULL DEFAULT 0,
                                       software_version TEXT NOT NULL DEFAULT '');
CREATE TABLE IF NOT EXISTS gaps(id INTEGER PRIMARY KEY, kind TEXT NOT NULL, topic TEXT NOT NULL,
                                writer_guid TEXT NOT NULL, service TEXT NOT NULL,
                                host TEXT NOT NULL, start_ns INTEGER NOT NULL,
                                end_ns INTEGER NOT NULL, duration_s REAL NOT NULL,
                                period_s REAL NOT NULL, threshold_s REAL NOT NULL,
                                seq_before INTEGER NOT NULL, seq_after INTEGER NOT NULL,
                                samples_lost INTEGER NOT NULL);
)sql";

std::string sqlite_message(sqlite3* db, int rc) {
  std::string m = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  return m + " (SQLite code " + std::to_string(rc) + ")";
}

struct Statement {
  Statement(sqlite3* db, const char* sql) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt, nullptr) != SQLITE_OK)
      throw StoreError(std::string("cannot prepare '") + sql + "': " + sqlite3_errmsg(db));
  }
  ~Statement() { sqlite3_finalize(stmt); }
  sqlite3_stmt* stmt = nullptr;
};

}  // namespace

std::string guid_hex(const uint8_t* bytes16) {
  static const char* digits = "0123456789abcdef";
  std::string s(32, '0');
  for (size_t i = 0; i < 16; ++i) {
    s[2 * i] = digits[bytes16[i] >> 4];
    s[(2 * i) + 1] = digits[bytes16[i] & 0xf];
  }
  return s;
}

std::string resolve_db_path(const std::string& session_or_db) {
  std::error_code ec;
  if (std::filesystem::is_directory(session_or_db, ec))
    return (std::filesystem::path(session_or_db) / "recording.db").string();
  return session_or_db;
}

// ---- writer ----

StoreWriter::StoreWriter(const std::string& path) : path_(path) {
  const int rc =
      sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
  if (rc != SQLITE_OK) {
    const std::string m = sqlite_message(db_, rc);
    sqlite3_close(db_);
    db_ = nullptr;
    throw StoreError("cannot open recording '" + path + "' for writing: " + m);
  }
  try {
    sqlite3_busy_timeout(db_, 2000);
    // WAL: readers (export, play, tests) never block the writer, and a crashed writer leaves a
    // database that opens cleanly with every committed transaction. synchronous=NORMAL keeps
    // commits durable against a process crash (kill -9); only an OS crash / power loss can lose
    // the last commits (never corrupt the file). See docs/recording.md.
    exec("PRAGMA journal_mode=WAL");
    exec("PRAGMA synchronous=NORMAL");
    exec(kSchema);
    exec(("INSERT OR IGNORE INTO meta(key, value) VALUES('schema_version', '" +
          std::to_string(kSchemaVersion) + "')")
             .c_str());
    if (sqlite3_prepare_v2(db_,
                           "INSERT OR IGNORE INTO samples(topic_id, source_ns, receipt_ns, "
                           "writer_guid, seq, payload) VALUES(?, ?, ?, ?, ?, ?)",
                           -1, &insert_, nullptr) != SQLITE_OK)
      throw StoreError(sqlite3_errmsg(db_));
  } catch (const StoreError& e) {
    sqlite3_finalize(insert_);
    sqlite3_close(db_);
    db_ = nullptr;
    throw StoreError("cannot initialise recording '" + path + "': " + e.what());
  }
}

StoreWriter::~StoreWriter() {
  sqlite3_finalize(insert_);
  if (db_) sqlite3_close(db_);
}

void StoreWriter::exec(const char* sql) {
  char* error = nullptr;
  const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, &error);
  if (rc != SQLITE_OK) {
    std::string m = error ? error : sqlite3_errstr(rc);
    sqlite3_free(error);
    throw StoreError(m + " (SQLite code " + std::to_string(rc) + ")");
  }
}

void StoreWriter::limit_pages(uint64_t pages) {
  if (pages == 0) return;
  exec(("PRAGMA max_page_count=" + std::to_string(pages)).c_str());
}

int64_t StoreWriter::topic_id(const std::string& name, const std::string& type) {
  {
    Statement find(db_, "SELECT id, type FROM topics WHERE name = ?");
    sqlite3_bind_text(find.stmt, 1, name.c_str(), -1, SQLITE_TRANSIENT);
    if (sqlite3_step(find.stmt) == SQLITE_ROW) return sqlite3_column_int64(find.stmt, 0);
  }
  Statement add(db_, "INSERT INTO topics(name, type) VALUES(?, ?)");
  sqlite3_bind_text(add.stmt, 1, name.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(add.stmt, 2, type.c_str(), -1, SQLITE_TRANSIENT);
  const int rc = sqlite3_step(add.stmt);
  if (rc != SQLITE_DONE)
    throw StoreError("cannot add topic '" + name + "' to '" + path_ +
                     "': " + sqlite_message(db_, rc));
  return sqlite3_last_insert_rowid(db_);
}

void StoreWriter::set_meta(const std::string& key, const std::string& value) {
  Statement set(db_, "INSERT OR REPLACE INTO meta(key, value) VALUES(?, ?)");
  sqlite3_bind_text(set.stmt, 1, key.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(set.stmt, 2, value.c_str(), -1, SQLITE_TRANSIENT);
  const int rc = sqlite3_step(set.stmt);
  if (rc != SQLITE_DONE)
    throw StoreError("cannot write meta '" + key + "' to '" + path_ +
                     "': " + sqlite_message(db_, rc));
}

void StoreWriter::set_idl(const IdlRow& row) {
  Statement set(db_, "INSERT OR REPLACE INTO idl(file, types, text) VALUES(?, ?, ?)");
  sqlite3_bind_text(set.stmt, 1, row.file.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(set.stmt, 2, row.types.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(set.stmt, 3, row.text.c_str(), -1, SQLITE_TRANSIENT);
  const int rc = sqlite3_step(set.stmt);
  if (rc != SQLITE_DONE)
    throw StoreError("cannot write the IDL of '" + row.file + "' to '" + path_ +
                     "': " + sqlite_message(db_, rc));
}

int64_t StoreWriter::begin_logger_run(int64_t start_ns, const std::string& software_version) {
  // The previous run's end: its clean stop, else (it died) the last sample it committed.
  std::optional<int64_t> previous_end;
  {
    Statement q(db_,
                "SELECT stop_ns, max(start_ns, (SELECT coalesce(max(receipt_ns), 0) FROM samples)) "
                "FROM logger_runs ORDER BY id DESC LIMIT 1");
    if (sqlite3_step(q.stmt) == SQLITE_ROW) {
      const int64_t stop_ns = sqlite3_column_int64(q.stmt, 0);
      previous_end = stop_ns > 0 ? stop_ns : sqlite3_column_int64(q.stmt, 1);
    }
  }
  if (previous_end && *previous_end < start_ns) {
    GapRecord g;
    g.kind = "logger";
    g.start_ns = *previous_end;
    g.end_ns = start_ns;
    add_gaps({g});
  }
  Statement add(db_, "INSERT INTO logger_runs(start_ns, software_version) VALUES(?, ?)");
  sqlite3_bind_int64(add.stmt, 1, start_ns);
  sqlite3_bind_text(add.stmt, 2, software_version.c_str(), -1, SQLITE_TRANSIENT);
  const int rc = sqlite3_step(add.stmt);
  if (rc != SQLITE_DONE)
    throw StoreError("cannot record the logger start in '" + path_ +
                     "': " + sqlite_message(db_, rc));
  return sqlite3_last_insert_rowid(db_);
}

void StoreWriter::end_logger_run(int64_t run_id, int64_t stop_ns) {
  Statement set(db_, "UPDATE logger_runs SET stop_ns = ? WHERE id = ?");
  sqlite3_bind_int64(set.stmt, 1, stop_ns);
  sqlite3_bind_int64(set.stmt, 2, run_id);
  const int rc = sqlite3_step(set.stmt);
  if (rc != SQLITE_DONE)
    throw StoreError("cannot record the logger stop in '" + path_ +
                     "': " + sqlite_message(db_, rc));
}

void StoreWriter::add_gaps(const std::vector<GapRecord>& gaps) {
  if (gaps.empty()) return;
  exec("BEGIN");
  try {
    Statement add(db_,
                  "INSERT INTO gaps(kind, topic, writer_guid, service, host, start_ns, end_ns, "
                  "duration_s, period_s, threshold_s, seq_before, seq_after, samples_lost) "
                  "VALUES(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    for (const GapRecord& g : gaps) {
      sqlite3_reset(add.stmt);
      int i = 0;
      for (const std::string* text : {&g.kind, &g.topic, &g.writer_guid, &g.service, &g.host})
        sqlite3_bind_text(add.stmt, ++i, text->c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_int64(add.stmt, ++i, g.start_ns);
      sqlite3_bind_int64(add.stmt, ++i, g.end_ns);
      sqlite3_bind_double(add.stmt, ++i, g.duration_s());
      sqlite3_bind_double(add.stmt, ++i, g.period_s);
      sqlite3_bind_double(add.stmt, ++i, g.threshold_s);
      sqlite3_bind_int64(add.stmt, ++i, g.seq_before);
      sqlite3_bind_int64(add.stmt, ++i, g.seq_after);
      sqlite3_bind_int64(add.stmt, ++i, g.samples_lost);
      const int rc = sqlite3_step(add.stmt);
      if (rc != SQLITE_DONE)
        throw StoreError("cannot record a gap in '" + path_ + "': " + sqlite_message(db_, rc));
    }
    exec("COMMIT");
  } catch (const StoreError&) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

BatchResult StoreWriter::write_batch(const std::vector<Record>& records) {
  BatchResult result;
  auto fail = [&](int rc) {
    result.ok = false;
    result.inserted = 0;
    result.duplicates = 0;
    result.error = sqlite_message(db_, rc);
    sqlite3_reset(insert_);
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    return result;
  };
  int rc = sqlite3_exec(db_, "BEGIN", nullptr, nullptr, nullptr);
  if (rc != SQLITE_OK) return fail(rc);
  for (const Record& r : records) {
    sqlite3_bind_int64(insert_, 1, r.topic_id);
    sqlite3_bind_int64(insert_, 2, r.source_ns);
    sqlite3_bind_int64(insert_, 3, r.receipt_ns);
    sqlite3_bind_text(insert_, 4, r.writer_guid.data(), static_cast<int>(r.writer_guid.size()),
                      SQLITE_STATIC);
    sqlite3_bind_int64(insert_, 5, r.seq);
    sqlite3_bind_blob(insert_, 6, r.payload.data(), static_cast<int>(r.payload.size()),
                      SQLITE_STATIC);
    rc = sqlite3_step(insert_);
    if (rc != SQLITE_DONE) return fail(rc);
    if (sqlite3_changes(db_) > 0)
      ++result.inserted;
    else
      ++result.duplicates;
    sqlite3_reset(insert_);
  }
  rc = sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr);
  if (rc != SQLITE_OK) return fail(rc);
  return result;
}

// ---- reader ----

namespace {

/// "file:" URI of `path` with SQLite's URI syntax characters escaped.
std::string file_uri(const std::string& path) {
  std::string uri = "file:";
  for (const unsigned char c : std::filesystem::absolute(path).string()) {
    if (c == '%' || c == '?' || c == '#' || c < 0x21 || c > 0x7e) {
      char hex[4];
      std::snprintf(hex, sizeof hex, "%%%02X", c);
      uri += hex;
    } else {
      uri += static_cast<char>(c);
    }
  }
  return uri;
}

/// A WAL recording in a directory nobody can write (a read-only mount, an archive): SQLite
/// cannot create the -shm file it needs to read it and says "unable to open database file".
/// With no -shm and no unmerged -wal nobody is writing and everything is in the file, so it is
/// read as immutable. Returns the URI to open, or "" for the ordinary open; throws when the
/// log holds transactions that a read-only directory keeps from being read.
std::string read_only_uri(const std::string& path) {
  std::error_code ec;
  const auto dir = std::filesystem::absolute(path).parent_path();
  if (::access(dir.c_str(), W_OK) == 0 || std::filesystem::exists(path + "-shm", ec)) return "";
  const auto wal_bytes = std::filesystem::file_size(path + "-wal", ec);
  if (!ec && wal_bytes > 0)
    throw StoreError("cannot read recording '" + path + "': its directory is read-only and " +
                     path + "-wal holds transactions not yet in the file (the logger did not " +
                     "stop cleanly); copy the session directory to writable storage and read it "
                     "there");
  return file_uri(path) + "?immutable=1";
}

}  // namespace

StoreReader::StoreReader(const std::string& path) : path_(path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    // "no recording at 'trunk.csv/recording.db'" for a file given as the session directory.
    const auto dir = std::filesystem::path(path).parent_path();
    if (!dir.empty() && std::filesystem::is_regular_file(dir, ec))
      throw StoreError("'" + dir.string() + "' is a file, not a session directory");
    throw StoreError("no recording at '" + path + "'");
  }
  const std::string immutable = read_only_uri(path);
  const int rc = immutable.empty()
                     ? sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr)
                     : sqlite3_open_v2(immutable.c_str(), &db_,
                                       SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr);
  if (rc != SQLITE_OK) {
    const std::string m = sqlite_message(db_, rc);
    sqlite3_close(db_);
    db_ = nullptr;
    throw StoreError("cannot open recording '" + path + "': " + m);
  }
  sqlite3_busy_timeout(db_, 2000);
  sqlite3_stmt* check = nullptr;
  if (sqlite3_prepare_v2(db_, "SELECT count(*) FROM topics", -1, &check, nullptr) != SQLITE_OK) {
    const std::string m = sqlite3_errmsg(db_);
    sqlite3_finalize(check);
    sqlite3_close(db_);
    db_ = nullptr;
    throw StoreError("'" + path + "' is not a CEAC recording: " + m);
  }
  sqlite3_finalize(check);
}

StoreReader::~StoreReader() {
  if (db_) sqlite3_close(db_);
}

std::vector<TopicRow> StoreReader::topics() const {
  Statement q(db_, "SELECT id, name, type FROM topics ORDER BY id");
  std::vector<TopicRow> rows;
  while (sqlite3_step(q.stmt) == SQLITE_ROW)
    rows.push_back({sqlite3_column_int64(q.stmt, 0),
                    reinterpret_cast<const char*>(sqlite3_column_text(q.stmt, 1)),
                    reinterpret_cast<const char*>(sqlite3_column_text(q.stmt, 2))});
  return rows;
}

std::map<std::string, std::string> StoreReader::meta() const {
  Statement q(db_, "SELECT key, value FROM meta");
  std::map<std::string, std::string> m;
  while (sqlite3_step(q.stmt) == SQLITE_ROW)
    m[reinterpret_cast<const char*>(sqlite3_column_text(q.stmt, 0))] =
        reinterpret_cast<const char*>(sqlite3_column_text(q.stmt, 1));
  return m;
}

bool StoreReader::has_table(const char* name) const {
  Statement q(db_, "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = ?");
  sqlite3_bind_text(q.stmt, 1, name, -1, SQLITE_TRANSIENT);
  return sqlite3_step(q.stmt) == SQLITE_ROW;
}

std::vector<IdlRow> StoreReader::idl() const {
  std::vector<IdlRow> rows;
  if (!has_table("idl")) return rows;
  Statement q(db_, "SELECT file, types, text FROM idl ORDER BY file");
  while (sqlite3_step(q.stmt) == SQLITE_ROW)
    rows.push_back({reinterpret_cast<const char*>(sqlite3_column_text(q.stmt, 0)),
                    reinterpret_cast<const char*>(sqlite3_column_text(q.stmt, 1)),
                    reinterpret_cast<const char*>(sqlite3_column_text(q.stmt, 2))});
  return rows;
}

std::vector<LoggerRun> StoreReader::logger_runs() const {
  std::vector<LoggerRun> runs;
  if (!has_table("logger_runs")) return runs;
  Statement q(db_,
              "SELECT id, start_ns, stop_ns, software_version FROM logger_runs ORDER BY start_ns");
  while (sqlite3_step(q.stmt) == SQLITE_ROW)
    runs.push_back({sqlite3_column_int64(q.stmt, 0), sqlite3_column_int64(q.stmt, 1),
                    sqlite3_column_int64(q.stmt, 2),
                    reinterpret_cast<const char*>(sqlite3_column_text(q.stmt, 3))});
  return runs;
}

std::vector<GapRecord> StoreReader::gaps() const {
  std::vector<GapRecord> rows;
  if (!has_table("gaps")) return rows;
  Statement q(db_,
              "SELECT id, kind, topic, writer_guid, service, host, start_ns, end_ns, period_s, "
              "threshold_s, seq_before, seq_after, samples_lost FROM gaps ORDER BY start_ns, id");
  auto text = [&](int i) {
    return std::string(reinterpret_cast<const char*>(sqlite3_column_text(q.stmt, i)));
  };
  while (sqlite3_step(q.stmt) == SQLITE_ROW) {
    GapRecord g;
    g.id = sqlite3_column_int64(q.stmt, 0);
    g.kind = text(1);
    g.topic = text(2);
    g.writer_guid = text(3);
    g.service = text(4);
    g.host = text(5);
    g.start_ns = sqlite3_column_int64(q.stmt, 6);
    g.end_ns = sqlite3_column_int64(q.stmt, 7);
    g.period_s = sqlite3_column_double(q.stmt, 8);
    g.threshold_s = sqlite3_column_double(q.stmt, 9);
    g.seq_before = sqlite3_column_int64(q.stmt, 10);
    g.seq_after = sqlite3_column_int64(q.stmt, 11);
    g.samples_lost = sqlite3_column_int64(q.stmt, 12);
    rows.push_back(std::move(g));
  }
  return rows;
}

uint64_t StoreReader::count(const std::string& topic) const {
  Statement q(db_, topic.empty() ? "SELECT count(*) FROM samples"
                                 : "SELECT count(*) FROM samples JOIN topics ON topics.id = "
                                   "samples.topic_id WHERE topics.name = ?");
  if (!topic.empty()) sqlite3_bind_text(q.stmt, 1, topic.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(q.stmt) != SQLITE_ROW) throw StoreError(sqlite3_errmsg(db_));
  return static_cast<uint64_t>(sqlite3_column_int64(q.stmt, 0));
}

void StoreReader::for_each(const SampleQuery& query,
                           const std::function<bool(const TopicRow&, const Record&)>& f) const {
  std::map<int64_t, TopicRow> by_id;
  for (auto& t : topics()) by_id[t.id] = t;
  std::string sql =
      "SELECT topic_id, source_ns, receipt_ns, writer_guid, seq, payload FROM samples WHERE 1";
  if (!query.topics.empty()) {
    sql += " AND topic_id IN (SELECT id FROM topics WHERE name IN (";
    for (size_t i = 0; i < query.topics.size(); ++i) sql += i ? ",?" : "?";
    sql += "))";
  }
  if (query.from_source_ns) sql += " AND source_ns >= " + std::to_string(*query.from_source_ns);
  if (query.to_source_ns) sql += " AND source_ns <= " + std::to_string(*query.to_source_ns);
  sql += query.order_by_receipt ? " ORDER BY receipt_ns, id" : " ORDER BY source_ns, id";
  Statement q(db_, sql.c_str());
  for (size_t i = 0; i < query.topics.size(); ++i)
    sqlite3_bind_text(q.stmt, static_cast<int>(i + 1), query.topics[i].c_str(), -1,
                      SQLITE_TRANSIENT);
  Record r;
  int rc;
  while ((rc = sqlite3_step(q.stmt)) == SQLITE_ROW) {
    r.topic_id = sqlite3_column_int64(q.stmt, 0);
    r.source_ns = sqlite3_column_int64(q.stmt, 1);
    r.receipt_ns = sqlite3_column_int64(q.stmt, 2);
    r.writer_guid = reinterpret_cast<const char*>(sqlite3_column_text(q.stmt, 3));
    r.seq = sqlite3_column_int64(q.stmt, 4);
    const auto* blob = static_cast<const uint8_t*>(sqlite3_column_blob(q.stmt, 5));
    r.payload.assign(blob, blob + sqlite3_column_bytes(q.stmt, 5));
    if (!f(by_id[r.topic_id], r)) return;
  }
  if (rc != SQLITE_DONE) throw StoreError("reading '" + path_ + "': " + sqlite_message(db_, rc));
}

std::string StoreReader::integrity_check() const {
  Statement q(db_, "PRAGMA integrity_check");
  std::string result;
  while (sqlite3_step(q.stmt) == SQLITE_ROW) {
    if (!result.empty()) result += "; ";
    result += reinterpret_cast<const char*>(sqlite3_column_text(q.stmt, 0));
  }
  return result;
}

}  // namespace ceac::recording
