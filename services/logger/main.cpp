// ceac-logger: records every sample of every topic of the topic table into one SQLite database
// per session (docs/recording.md). DDS callbacks only serialize and enqueue; a writer thread
// commits batches. Lost / rejected samples, queue overflows and write errors are counted in the
// heartbeat; a write error turns the health FAULT but the logger keeps running (and counting).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>
#include <vector>

#include "dds/endpoint.hpp"
#include "dds/health.hpp"
#include "dds/service_options.hpp"
#include "recording/codec.hpp"
#include "recording/recorder.hpp"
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
};

LoggerConfig load_config(const std::string& path) {
  LoggerConfig c;
  auto r = util::ConfigReader::from_file(path);
  r.reject_unknown("", {"commit_period_s", "max_queued", "heartbeat_period_s", "counters_period_s",
                        "log_level", "test_max_db_pages"});
  c.commit_period_s = r.get("commit_period_s", c.commit_period_s, util::in_range(0.001, 0.1));
  c.max_queued = static_cast<size_t>(
      r.get<double>("max_queued", static_cast<double>(c.max_queued), util::positive()));
  c.heartbeat_period_s = r.get("heartbeat_period_s", c.heartbeat_period_s, util::positive());
  c.counters_period_s = r.get("counters_period_s", c.counters_period_s, util::positive());
  c.log_level = r.get<std::string>("log_level", c.log_level);
  c.test_max_db_pages =
      static_cast<uint64_t>(r.get<double>("test_max_db_pages", 0.0, util::non_negative()));
  return c;
}

/// Shared by every topic's reader callback.
struct Sink {
  recording::Recorder& recorder;
  std::atomic<uint64_t> serialize_errors{0};
};

/// One reader per topic; the callback runs on a Fast DDS thread and only serializes + enqueues.
class AnyTopicReader {
 public:
  virtual ~AnyTopicReader() = default;
  virtual uint64_t lost() const = 0;
  virtual uint64_t rejected() const = 0;
  virtual int32_t matched() const = 0;
};

template <typename TopicT>
class TopicReader : public AnyTopicReader, private dds::fdds::DataReaderListener {
 public:
  TopicReader(dds::Participant& p, Sink& sink, int64_t topic_id)
      : participant_(p), sink_(sink), topic_id_(topic_id) {
    dds::fdds::Topic* topic = p.topic<typename TopicT::pubsub>(TopicT::name);
    reader_ = p.subscriber()->create_datareader(topic, qos(p), this, dds::fdds::StatusMask::all());
    if (reader_ == nullptr)
      throw dds::DdsError(std::string("cannot create DDS reader on ") + TopicT::name);
  }
  ~TopicReader() override {
    reader_->set_listener(nullptr);
    participant_.subscriber()->delete_datareader(reader_);
  }
  uint64_t lost() const override { return lost_.load(); }
  uint64_t rejected() const override { return rejected_.load(); }
  int32_t matched() const override { return matched_.load(); }

  /// KEEP_ALL, no deadline; reliable where the topic is (a RELIABLE reader would not match the
  /// BEST_EFFORT control-path writers). Durability stays the topic's: transient-local topics hand
  /// a late-starting logger their history (duplicates are ignored by the store). The resource
  /// limits are set here because KEEP_ALL needs max_samples >= max_instances x per-instance
  /// (keyed topics: several mocap sources, one heartbeat instance per service). An XML
  /// data_reader profile named like the topic gives reliability and durability (to match the
  /// deployment's writers), but never the history or the deadline: the logger keeps everything.
  static dds::fdds::DataReaderQos qos(dds::Participant& p) {
    dds::EndpointOptions o;
    o.deadline_s = 0.0;
    o.history_depth = 1;
    o.reliable = TopicT::qos.reliable ? 1 : 0;
    dds::fdds::DataReaderQos q = dds::reader_qos(p, TopicT::name, TopicT::qos, o);
    q.history().kind = dds::fdds::KEEP_ALL_HISTORY_QOS;
    q.deadline().period = eprosima::fastrtps::c_TimeInfinite;
    q.resource_limits().max_instances = 100;
    q.resource_limits().max_samples_per_instance = 2000;
    q.resource_limits().max_samples = 200000;
    q.resource_limits().allocated_samples = 1000;
    return q;
  }

 private:
  using ReturnCode_t = dds::ReturnCode_t;
  void on_data_available(dds::fdds::DataReader* reader) override {
    dds::fdds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      recording::Record r;
      r.topic_id = topic_id_;
      r.receipt_ns = util::wall_ns();
      r.source_ns = static_cast<int64_t>(info.source_timestamp.seconds()) * 1'000'000'000 +
                    info.source_timestamp.nanosec();
      const auto& guid = info.sample_identity.writer_guid();
      uint8_t bytes[16];
      std::copy(guid.guidPrefix.value, guid.guidPrefix.value + 12, bytes);
      std::copy(guid.entityId.value, guid.entityId.value + 4, bytes + 12);
      r.writer_guid = recording::guid_hex(bytes);
      r.seq = static_cast<int64_t>(info.sample_identity.sequence_number().to64long());
      if (!codec_.serialize(sample_, r.payload)) {
        sink_.serialize_errors.fetch_add(1);
        continue;
      }
      sink_.recorder.enqueue(std::move(r));
    }
  }
  void on_sample_lost(dds::fdds::DataReader*, const dds::fdds::SampleLostStatus& s) override {
    lost_.store(static_cast<uint64_t>(s.total_count));
  }
  void on_sample_rejected(dds::fdds::DataReader*,
                          const dds::fdds::SampleRejectedStatus& s) override {
    rejected_.store(static_cast<uint64_t>(s.total_count));
  }
  void on_subscription_matched(dds::fdds::DataReader*,
                               const dds::fdds::SubscriptionMatchedStatus& s) override {
    matched_.store(s.current_count);
  }

  dds::Participant& participant_;
  Sink& sink_;
  int64_t topic_id_;
  recording::Codec<TopicT> codec_;  // used only on the reader's listener thread
  typename TopicT::type sample_;
  std::atomic<uint64_t> lost_{0}, rejected_{0};
  std::atomic<int32_t> matched_{0};
  dds::fdds::DataReader* reader_ = nullptr;
};

int run(int argc, char** argv) {
  CLI::App app{"ceac-logger: records every topic into one SQLite database per session"};
  std::string config_path, db_path, session_dir;
  double duration_s = 0.0;
  dds::ServiceOptions service;
  app.add_option("--config", config_path, "YAML configuration (keys: docs/recording.md)");
  auto* db_opt = app.add_option("--db", db_path, "SQLite database to record into");
  app.add_option("--session-dir", session_dir, "Session directory: records into DIR/recording.db")
      ->excludes(db_opt);
  app.add_option("--duration", duration_s, "Exit after this many seconds (0 = until SIGINT)");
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
  try {
    const std::filesystem::path parent = std::filesystem::absolute(db_path).parent_path();
    if (access(parent.c_str(), W_OK) != 0)
      throw std::runtime_error("cannot record into '" + db_path + "': directory '" +
                               parent.string() + "' is not writable");
    store_ptr = std::make_unique<recording::StoreWriter>(db_path);
    store_ptr->set_meta("software_version", CEAC_VERSION);
    store_ptr->set_meta("last_logger_start_ns", std::to_string(util::wall_ns()));
    store_ptr->set_meta("domain", std::to_string(dds_options.domain_id));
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
  recording::Recorder recorder(store, rcfg, [&](const std::string& error) {
    if (error.empty()) {
      log->warn("recording writes succeed again");
      health.set_status(msg::SERVICE_OK, "recording into " + db_path);
    } else {
      log->error("cannot write recording '{}': {}", db_path, error);
      health.set_status(msg::SERVICE_FAULT, "cannot write recording " + db_path + ": " + error);
    }
  });
  Sink sink{recorder};
  std::vector<std::unique_ptr<AnyTopicReader>> readers;
  size_t i = 0;
  recording::for_each_topic([&](auto tag) {
    using Tag = decltype(tag);
    readers.push_back(std::make_unique<TopicReader<Tag>>(participant, sink, topic_ids[i++].second));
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
    health.set_counter("serialize_errors", sink.serialize_errors.load());
    health.set_counter("queued", c.queued);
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
  const auto c = publish_counters();
  health.publish_now();
  log->info("stopped: {} received, {} committed, {} duplicates, {} dropped, {} write errors",
            c.received, c.committed, c.duplicates, c.dropped_queue_full, c.write_errors);
  return c.write_errors > 0 ? 2 : 0;
}

}  // namespace
}  // namespace ceac

int main(int argc, char** argv) {
  return ceac::util::guarded_main("ceac-logger", ceac::run, argc, argv);
}
