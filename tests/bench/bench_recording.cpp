// Sustained samples/s into the recording store with zero loss, and peak memory.
//   BM_StoreDirect   baseline: the same records straight into StoreWriter::write_batch (no queue,
//                    no thread), batches of 5000;
//   BM_Recorder      the logger's path: a producer thread enqueues, the writer thread commits
//                    every 50 ms; fails if any record is dropped or not committed.
// Payload: a serialized MocapFrame (the session's most frequent sample).
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <unistd.h>

#include <filesystem>

#include "recording/codec.hpp"
#include "recording/recorder.hpp"
#include "recording/store.hpp"

namespace {

using namespace ceac;

std::vector<uint8_t> frame_payload() {
  msg::MocapFrame f;
  f.source_id("sim");
  f.frame(1);
  f.sample_time_ns(1'700'000'000'000'000'000LL);
  f.pen_m({0.1, 0.2, 0.003});
  f.pen_valid(true);
  f.trunk_deg(4.2);
  f.shoulder_deg(33.1);
  f.elbow_deg(71.5);
  recording::Codec<dds::MocapFrameTopic> codec;
  std::vector<uint8_t> bytes;
  codec.serialize(f, bytes);
  return bytes;
}

std::string fresh_db() {
  const auto path =
      std::filesystem::temp_directory_path() / ("ceac-bench-" + std::to_string(getpid()) + ".db");
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path.string() + suffix);
  return path.string();
}

recording::Record make(int64_t topic, int64_t i, const std::vector<uint8_t>& payload) {
  recording::Record r;
  r.topic_id = topic;
  r.source_ns = 1'700'000'000'000'000'000LL + i * 16'666'667;
  r.receipt_ns = r.source_ns + 250'000;
  r.writer_guid = "0110a1b2c3d4e5f60708090a00000103";
  r.seq = i + 1;
  r.payload = payload;
  return r;
}

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // ru_maxrss is in kB on Linux
}

constexpr int64_t kRecords = 100'000;

void BM_StoreDirect(benchmark::State& state) {
  const auto payload = frame_payload();
  for (auto _ : state) {
    state.PauseTiming();
    const std::string db = fresh_db();
    recording::StoreWriter store(db);
    const int64_t topic = store.topic_id("ceac/mocap/frame", "ceac::msg::MocapFrame");
    std::vector<recording::Record> batch;
    state.ResumeTiming();
    uint64_t inserted = 0;
    for (int64_t i = 0; i < kRecords; ++i) {
      batch.push_back(make(topic, i, payload));
      if (batch.size() == 5000) {
        inserted += store.write_batch(batch).inserted;
        batch.clear();
      }
    }
    inserted += store.write_batch(batch).inserted;
    if (inserted != static_cast<uint64_t>(kRecords)) state.SkipWithError("records not inserted");
  }
  state.SetItemsProcessed(state.iterations() * kRecords);
  state.counters["payload_bytes"] = static_cast<double>(payload.size());
  state.counters["peak_rss_mb"] = peak_rss_mb();
}

void BM_Recorder(benchmark::State& state) {
  const auto payload = frame_payload();
  for (auto _ : state) {
    state.PauseTiming();
    const std::string db = fresh_db();
    recording::StoreWriter store(db);
    const int64_t topic = store.topic_id("ceac/mocap/frame", "ceac::msg::MocapFrame");
    state.ResumeTiming();
    recording::RecorderCounters c;
    {
      recording::Recorder recorder(store, {});
      for (int64_t i = 0; i < kRecords; ++i) recorder.enqueue(make(topic, i, payload));
      recorder.flush();
      c = recorder.counters();
    }
    if (c.dropped_queue_full != 0 || c.committed != static_cast<uint64_t>(kRecords) ||
        c.write_errors != 0)
      state.SkipWithError("samples lost");
  }
  state.SetItemsProcessed(state.iterations() * kRecords);
  state.counters["peak_rss_mb"] = peak_rss_mb();
}

BENCHMARK(BM_StoreDirect)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(BM_Recorder)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
