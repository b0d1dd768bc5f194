// ceac-logger: records every sample of every topic of the topic table into one SQLite database
// per session (docs/recording.md). DDS callbacks only enqueue the payload as received (it is
// never decoded: dds::TopicCapture); a writer thread commits batches. Lost / rejected samples,
// queue overflows and write errors are counted in the heartbeat; a write error turns the health
// FAULT but the logger keeps running (and counting).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>
#include <type_traits>
#include <vector>

#include "dds/endpoint.hpp"
#include "dds/health.hpp"
#include "dds/raw_capture.hpp"
#include "dds/service_options.hpp"
#include "recording/build_info.hpp"
#include "recording/codec.hpp"
#include "recording/recorder.hpp"
#include "recording/schema.hpp"
#include "util/cli_checks.hpp"
#include "util/clock.hpp"
#include "util/config.hpp"
#include "util/guarded_main.hpp"
#include "util/logging.hpp"
#include "util/signals.hpp"

namespace ceac {
namespace {

struct LoggerConfig {
  double commit_period_s = 0.05;    ///< longest time between commits (s), <= 0.1
  size_t max_queued = 2'000'000;    ///< samples waiting for the writer before drops
  double heartbeat_period_s = 0.5;  ///< heartbeat period (s)
  double counters_period_s = 0.2;   ///< how often the counters are copied into the heartbeat (s)
  std::string log_level = "info";   ///< spdlog level
  /// Caps the database size in pages (writes then fail as on a full disk); tests only, 0 = none.
  uint64_t test_max_db_pages = 0;
  /// Periodic topics watched for gaps (table `gaps`): a silence of a stream longer than
  /// gap_periods of its own period, and at least gap_min_s, is recorded as a gap.
  std::vector<std::string> gap_topics = {
      dds::TrackerPoseTopic::name, dds::TrunkAngleTopic::name,      dds::ElbowCommandTopic::name,
      dds::ElbowStateTopic::name,  dds::ControllerStateTopic::name, dds::HeartbeatTopic::name,
      dds::MocapFrameTopic::name};
  recording::GapConfig gaps;
};

LoggerConfig load_config(const std::string& path) {
  LoggerConfig c;
  auto r = util::ConfigReader::from_file(path);
  r.reject_unknown(
      "", {"commit_period_s", "max_queued", "heartbeat_period_s", "counters_period_s", "log_level",
           "test_max_db_pages", "gap_topics", "gap_periods", "gap_min_s"});
  c.commit_period_s = r.get("commit_period_s", c.commit_period_s, util::in_range(0.001, 0.1));
  // Bounded before the casts: 0.5 became a queue of 0 and 1e30 (undefined behaviour) one that
  // dropped every sample, while the logger ran and looked healthy.
  c.max_queued = static_cast<size_t>(
      r.get<double>("max_queued", static_cast<double>(c.max_queued), util::in_range(1, 1e9)));
  c.heartbeat_period_s = r.get("heartbeat_period_s", c.heartbeat_period_s, util::positive());
  c.counters_period_s = r.get("counters_period_s", c.counters_period_s, util::positive());
  c.log_level = r.get<std::string>("log_level", c.log_level);
  c.test_max_db_pages =
      static_cast<uint64_t>(r.get<double>("test_max_db_pages", 0.0, util::in_range(0, 4e9)));
  c.gap_topics = r.get("gap_topics", c.gap_topics);
  std::vector<std::string> known;
  recording::for_each_topic([&](auto tag) { known.push_back(decltype(tag)::name); });
  for (const std::string& name : c.gap_topics)
    if (std::find(known.begin(), known.end(), name) == known.end())
      throw util::ConfigError(path + ": key 'gap_topics': '" + name +
                              "' is not a topic of the topic table");
  c.gaps.periods = r.get("gap_periods", c.gaps.periods, util::in_range(1.5, 1000.0));
  c.gaps.min_s = r.get("gap_min_s", c.gaps.min_s, util::positive());
  return c;
}

int run(int argc, char** argv) {
  CLI::App app{"ceac-logger: records every topic into one SQLite database per session"};
  std::string config_path, db_path, session_dir;
  double duration_s = 0.0;
  dds::ServiceOptions service;
  app.add_option("--config", config_path, "YAML configuration (keys: docs/recording.md)");
  auto* db_opt = app.add_option("--db", db_path, "SQLite database to record into");
  app.add_option("--session-dir", session_dir, "Session directory: records into DIR/recording.db")
      ->excludes(db_opt);
  util::add_duration_option(app, duration_s);
  dds::add_service_options(app, service);
  CLI11_PARSE(app, argc, argv);

  LoggerConfig cfg = config_path.empty() ? LoggerConfig{} : load_config(config_path);
  cfg.log_level = service.level_or(cfg.log_level);
  const dds::ParticipantOptions dds_options = service.participant("ceac-logger");
  auto log = util::setup_logging("ceac-logger", {cfg.log_level, service.log_file});
  if (db_path.empty() && session_dir.empty())
    throw std::runtime_error("give --db PATH or --session-dir DIR");
  if (!session_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(session_dir, ec);
    if (ec)
      throw std::runtime_error("cannot create session directory '" + session_dir +
                               "': " + ec.message());
    db_path = (std::filesystem::path(session_dir) / "recording.db").string();
  }
  dds::Participant participant(dds_options);
  dds::HealthReporter health(participant, "ceac-logger", cfg.heartbeat_period_s);
  // A recording that cannot be opened (unwritable directory, unreadable database) is a start-up
  // error naming the path; it is also announced as a FAULT heartbeat, so that an operator watching
  // `ceac monitor` sees why the logger went away.
  std::unique_ptr<recording::StoreWriter> store_ptr;
  std::vector<std::pair<std::string, int64_t>> topic_ids;
  int64_t logger_run = 0;
  try {
    const std::filesystem::path parent = std::filesystem::absolute(db_path).parent_path();
    if (access(parent.c_str(), W_OK) != 0)
      throw std::runtime_error("cannot record into '" + db_path + "': directory '" +
                               parent.string() + "' is not writable");
    store_ptr = std::make_unique<recording::StoreWriter>(db_path);
    store_ptr->set_meta("software_version", CEAC_VERSION);
    store_ptr->set_meta("software_commit",
                        std::string(CEAC_GIT_COMMIT) + (CEAC_GIT_DIRTY ? "+changes" : ""));
    store_ptr->set_meta("last_logger_start_ns", std::to_string(util::wall_ns()));
    store_ptr->set_meta("domain", std::to_string(dds_options.domain_id));
    // Self-describing: the IDL of every recorded type, and this run (a restart inside a trial
    // leaves a gap that `ceac export` flags).
    recording::write_schema(*store_ptr);
    logger_run = store_ptr->begin_logger_run(util::wall_ns(), CEAC_VERSION);
    store_ptr->limit_pages(cfg.test_max_db_pages);
    recording::for_each_topic([&](auto tag) {
      using Tag = decltype(tag);
      recording::Codec<Tag> codec;
      topic_ids.emplace_back(Tag::name, store_ptr->topic_id(Tag::name, codec.type_name()));
    });
  } catch (const std::exception& e) {
    health.set_status(msg::SERVICE_FAULT, e.what());
    // The heartbeat is volatile: give a running monitor the time to match (discovery on a LAN
    // takes well under a second), then repeat the alarm and leave.
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (health.matched() == 0 && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    health.publish_now();
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    throw;
  }
  recording::StoreWriter& store = *store_ptr;

  recording::RecorderConfig rcfg;
  rcfg.commit_period_s = cfg.commit_period_s;
  rcfg.max_queued = cfg.max_queued;
  rcfg.gaps = cfg.gaps;
  for (const std::string& name : cfg.gap_topics) {
    auto it = std::find_if(topic_ids.begin(), topic_ids.end(),
                           [&](const auto& t) { return t.first == name; });
    if (it != topic_ids.end()) rcfg.gap_topics[it->second] = name;
  }
  recording::Recorder recorder(store, rcfg, [&](const std::string& error) {
    if (error.empty()) {
      log->warn("recording writes succeed again");
      health.set_status(msg::SERVICE_OK, "recording into " + db_path);
    } else {
      log->error("cannot write recording '{}': {}", db_path, error);
      health.set_status(msg::SERVICE_FAULT, "cannot write recording " + db_path + ": " + error);
    }
  });
  // Captured as received (no decode + encode), on a participant of its own: this one's
  // heartbeat writer holds the typed heartbeat topic, the capture needs the raw one.
  dds::Participant capture_participant(dds_options);
  std::vector<std::unique_ptr<dds::AnyCapture>> readers;
  size_t i = 0;
  recording::for_each_topic([&](auto tag) {
    using Tag = decltype(tag);
    const int64_t topic_id = topic_ids[i++].second;
    readers.push_back(std::make_unique<dds::TopicCapture<Tag>>(
        capture_participant, [&recorder, topic_id](dds::CapturedSample&& c) {
          if constexpr (std::is_same_v<Tag, dds::HeartbeatTopic>) {
            // Heartbeats name the participant that sends them: its streams' gaps carry the
            // service and host, and its last heartbeat ends its streams without a gap.
            thread_local recording::Codec<Tag> codec;
            msg::Heartbeat beat;
            if (codec.deserialize(c.payload, beat))
              recorder.describe_participant(
                  recording::participant_prefix(recording::guid_hex(c.writer_guid.data())),
                  beat.service(), beat.host(), beat.status() == msg::SERVICE_STOPPING);
          }
          recording::Record r;
          r.topic_id = topic_id;
          r.receipt_ns = util::wall_ns();
          r.source_ns = c.source_ns;
          r.writer_guid = recording::guid_hex(c.writer_guid.data());
          r.seq = c.seq;
          r.payload = std::move(c.payload);
          recorder.enqueue(std::move(r));
        }));
  });

  util::install_stop_handlers();
  log->info("domain {}, recording {} topics into {}", dds_options.domain_id, readers.size(),
            db_path);
  health.set_status(msg::SERVICE_OK, "recording into " + db_path);
  const auto start = std::chrono::steady_clock::now();
  auto publish_counters = [&] {
    const auto c = recorder.counters();
    uint64_t lost = 0, rejected = 0;
    for (const auto& r : readers) lost += r->lost(), rejected += r->rejected();
    health.set_counter("received", c.received);
    health.set_counter("committed", c.committed);
    health.set_counter("duplicates", c.duplicates);
    health.set_counter("lost", lost);
    health.set_counter("rejected", rejected);
    health.set_counter("dropped_queue_full", c.dropped_queue_full);
    health.set_counter("write_errors", c.write_errors);
    health.set_counter("unstored", c.unstored);
    health.set_counter("serialize_errors", 0);  // kept for monitors: nothing is re-encoded
    health.set_counter("queued", c.queued);
    health.set_counter("gaps", c.gaps);
    health.set_counter("silent_streams", recorder.silent_streams(util::wall_ns()));
    return c;
  };
  while (!util::stop_requested()) {
    std::this_thread::sleep_for(std::chrono::duration<double>(cfg.counters_period_s));
    publish_counters();
    if (duration_s > 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >=
            duration_s)
      break;
  }
  // Stop taking samples, commit what is queued, report the final counts.
  readers.clear();
  recorder.flush();
  recorder.close_gaps(util::wall_ns());
  const auto c = publish_counters();
  try {
    store.end_logger_run(logger_run, util::wall_ns());
  } catch (const recording::StoreError& e) {
    log->error("{}", e.what());
  }
  health.publish_now();
  log->info(
      "stopped: {} received, {} committed, {} duplicates, {} dropped, {} write errors, {} gaps",
      c.received, c.committed, c.duplicates, c.dropped_queue_full, c.write_errors, c.gaps);
  return c.write_errors > 0 ? 2 : 0;
}

}  // namespace
}  // namespace ceac

int main(int argc, char** argv) {
  return ceac::util::guarded_main("ceac-logger", ceac::run, argc, argv);
}
