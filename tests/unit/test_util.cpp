// Config, CSV and loop statistics helpers.
#include <gtest/gtest.h>

#include <limits>
#include <thread>

#include "support.hpp"
#include "util/config.hpp"
#include "util/csv.hpp"
#include "util/errno_text.hpp"
#include "util/loop_stats.hpp"
#include "util/names.hpp"
#include "util/percentile.hpp"
#include "util/queue_delay.hpp"
#include "util/source_lock.hpp"

using ceac::util::ConfigError;
using ceac::util::ConfigReader;

namespace {
ConfigReader reader(const std::string& yaml) { return ConfigReader(YAML::Load(yaml), "test.yaml"); }

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Config, ReadsValuesWithDefaults) {
  auto r = reader("controller:\n  zeta_deg: 1.5\n  mode: ccc\n");
  EXPECT_DOUBLE_EQ(r.get<double>("controller.zeta_deg", 2.0), 1.5);
  EXPECT_DOUBLE_EQ(r.get<double>("controller.fc_hz", 0.1), 0.1);
  EXPECT_EQ(r.require<std::string>("controller.mode"), "ccc");
  EXPECT_TRUE(r.has("controller.mode"));
  EXPECT_FALSE(r.has("controller.nope"));
  EXPECT_EQ(r.child("controller").get<std::string>("mode", ""), "ccc");
}

TEST(Config, ErrorsNameTheKeyAndTheBadValue) {
  auto r = reader("controller:\n  zeta_deg: -1\n  fc_hz: fast\n  mode: wild\n");
  std::string e =
      error_of([&] { r.get<double>("controller.zeta_deg", 2.0, ceac::util::non_negative()); });
  EXPECT_NE(e.find("test.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("controller.zeta_deg"), std::string::npos) << e;
  EXPECT_NE(e.find("'-1'"), std::string::npos) << e;
  EXPECT_NE(e.find(">= 0"), std::string::npos) << e;
  e = error_of([&] { r.get<double>("controller.fc_hz", 0.1); });
  EXPECT_NE(e.find("controller.fc_hz"), std::string::npos) << e;
  EXPECT_NE(e.find("'fast'"), std::string::npos) << e;
  EXPECT_NE(e.find("number"), std::string::npos) << e;
  e = error_of([&] {
    r.get<std::string>("controller.mode", "ceac", ceac::util::one_of({"ceac", "ccc", "locked"}));
  });
  EXPECT_NE(e.find("'wild'"), std::string::npos) << e;
  EXPECT_NE(e.find("ceac, ccc, locked"), std::string::npos) << e;
  e = error_of([&] { r.require<double>("controller.gain"); });
  EXPECT_NE(e.find("missing required key 'controller.gain'"), std::string::npos) << e;
  e = error_of([&] { r.child("controller").get<double>("fc_hz", 0.1); });
  EXPECT_NE(e.find("controller.fc_hz"), std::string::npos) << e;  // full path from a child
  e = error_of([&] { r.reject_unknown("controller", {"zeta_deg", "fc_hz"}); });
  EXPECT_NE(e.find("unknown key 'controller.mode'"), std::string::npos) << e;
}

// YAML reads .inf and .nan as floats; positive() alone let `max_velocity_deg_s: .inf` through,
// which disabled the velocity clamp of the elbow.
TEST(Config, NonFiniteNumbersAreRefusedByName) {
  auto r = reader("limits:\n  max_velocity_deg_s: .inf\n  min_flexion_deg: -.inf\n  x: .nan\n");
  for (const char* key : {"limits.max_velocity_deg_s", "limits.min_flexion_deg", "limits.x"}) {
    const std::string e = error_of([&] { r.get<double>(key, 1.0, ceac::util::positive()); });
    EXPECT_NE(e.find(key), std::string::npos) << e;
    EXPECT_NE(e.find("not a finite number"), std::string::npos) << e;
  }
  EXPECT_DOUBLE_EQ(reader("v: 1e300\n").get<double>("v", 0.0), 1e300);  // large is finite
}

TEST(Config, FileErrorsNameTheFile) {
  std::string e = error_of([] { ConfigReader::from_file("/nonexistent/x.yaml"); });
  EXPECT_NE(e.find("/nonexistent/x.yaml"), std::string::npos);
  EXPECT_THROW(ConfigReader::from_file("/nonexistent/x.yaml"), ConfigError);
}

// yaml-cpp 0.7 keeps both entries of a duplicated key and `node[key]` answers the first: the
// second `max_velocity_deg_s:` a user added below the first was silently not the one in force.
TEST(Config, DuplicateKeysAreRefusedWithPathAndLine) {
  ceac::test::TempDir dir;
  const auto load_error = [&](const std::string& yaml) {
    const std::string path = dir.file("dup.yaml");
    ceac::test::write_file(path, yaml);
    return error_of([&] { ConfigReader::from_file(path); });
  };
  std::string e = load_error("mode: ceac\nperiod_s: 0.01\nmode: ccc\n");
  EXPECT_NE(e.find(dir.file("dup.yaml")), std::string::npos) << e;
  EXPECT_NE(e.find("'mode'"), std::string::npos) << e;
  EXPECT_NE(e.find("line 3"), std::string::npos) << e;
  EXPECT_NE(e.find("line 1"), std::string::npos) << e;  // where the first one is
  e = load_error(
      "limits:\n  max_velocity_deg_s: 40\n  min_flexion_deg: 5\n"
      "  max_velocity_deg_s: 1e308\n");
  EXPECT_NE(e.find("'limits.max_velocity_deg_s'"), std::string::npos) << e;
  EXPECT_NE(e.find("line 4"), std::string::npos) << e;
  e = load_error("processes:\n  - name: a\n  - name: b\n    args: [x]\n    name: c\n");
  EXPECT_NE(e.find("'processes[1].name'"), std::string::npos) << e;
  EXPECT_NE(e.find("line 5"), std::string::npos) << e;
  // A section given twice is a duplicate too (its keys would be lost, not merged).
  e = load_error("limits:\n  a: 1\nloop:\n  b: 2\nlimits:\n  c: 3\n");
  EXPECT_NE(e.find("'limits'"), std::string::npos) << e;
  EXPECT_FALSE(load_error("a: 1\na: 1\n").empty());  // even with the same value
  // The same key in different mappings is fine.
  ceac::test::write_file(dir.file("ok.yaml"), "a:\n  x: 1\nb:\n  x: 2\nl:\n  - x: 1\n  - x: 2\n");
  EXPECT_EQ(ConfigReader::from_file(dir.file("ok.yaml")).get<int>("b.x", 0), 2);
}

TEST(Csv, ParsesAndReportsFileLineColumn) {
  auto t = ceac::util::parse_csv("# comment\nt, phi_deg\n0,1\n\n0.1, 2.5\n0.2,abc\n", "in.csv");
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_EQ(t.header[1], "phi_deg");
  EXPECT_DOUBLE_EQ(t.number(1, 1), 2.5);
  EXPECT_EQ(t.lines[2], 6u);
  std::string e = error_of([&] { t.number(2, 1); });
  EXPECT_EQ(e, "in.csv:6:2: column 'phi_deg': 'abc' is not a finite number");
  e = error_of([&] { t.require("qw"); });
  EXPECT_NE(e.find("in.csv:1: missing column 'qw'"), std::string::npos) << e;
  e = error_of([] { ceac::util::parse_csv("a,b\n1,2,3\n", "w.csv"); });
  EXPECT_NE(e.find("w.csv:2:"), std::string::npos) << e;
  EXPECT_FALSE(ceac::util::parse_double("nan"));
  EXPECT_FALSE(ceac::util::parse_double("1.0x"));
  EXPECT_FALSE(ceac::util::parse_double(""));
}

TEST(Csv, ReadsAByteOrderMarkAndCrlfAndNamesADirectory) {
  // What a spreadsheet's "CSV UTF-8" export writes: a BOM before the header, CRLF line ends.
  auto t = ceac::util::parse_csv("\xEF\xBB\xBFt,phi_deg\r\n0,1\r\n0.1,2\r\n", "bom.csv");
  ASSERT_EQ(t.header.size(), 2u);
  EXPECT_EQ(t.header[0], "t");
  EXPECT_EQ(t.require("t"), 0u);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_DOUBLE_EQ(t.number(1, 1), 2.0);
  // A BOM anywhere else is data, and still an error in a number.
  auto u = ceac::util::parse_csv(
      "t\n\xEF\xBB\xBF"
      "1\n",
      "mid.csv");
  EXPECT_THROW(u.number(0, 0), ceac::util::CsvError);
  const std::string dir = ::testing::TempDir();
  std::string e = error_of([&] { ceac::util::read_csv(dir); });
  EXPECT_NE(e.find("is a directory"), std::string::npos) << e;
}

TEST(ErrnoText, NamesTheErrorFromAnyThread) {
  EXPECT_EQ(ceac::util::errno_text(ENOENT), "No such file or directory");
  EXPECT_EQ(ceac::util::errno_text(EACCES), "Permission denied");
  EXPECT_EQ(ceac::util::errno_text(99999), "Unknown error 99999");
  // Two threads asking for different errors each get their own text (strerror may not).
  std::string a, b;
  std::thread ta([&] {
    for (int i = 0; i < 1000; ++i) a = ceac::util::errno_text(ENOENT);
  });
  std::thread tb([&] {
    for (int i = 0; i < 1000; ++i) b = ceac::util::errno_text(EACCES);
  });
  ta.join();
  tb.join();
  EXPECT_EQ(a, "No such file or directory");
  EXPECT_EQ(b, "Permission denied");
}

TEST(LoopStats, PeriodsAndOverruns) {
  ceac::util::LoopStats stats(0.01, 100);
  int64_t t = 1000;
  for (int i = 0; i < 50; ++i) stats.tick(t += 10'000'000);
  stats.tick(t += 30'000'000);  // one overrun
  auto s = stats.snapshot();
  EXPECT_EQ(s.iterations, 51u);
  EXPECT_EQ(s.overruns, 1u);
  EXPECT_NEAR(s.period_max_s, 0.03, 1e-12);
  EXPECT_NEAR(s.period_p99_s, 0.03, 1e-12);
  EXPECT_NEAR(s.period_mean_s, (49 * 0.01 + 0.03) / 50, 1e-12);
}

// The monitor's and the latency benchmarks' convention: element floor(q * n) of the sorted
// values, clamped to the last; 0 for no samples.
TEST(Percentile, NearestRankAtOrAboveQ) {
  const std::vector<double> ten = {9, 1, 8, 2, 7, 3, 6, 4, 5, 10};  // 1..10, shuffled
  EXPECT_EQ(ceac::util::percentile(ten, 0.5), 6.0);
  EXPECT_EQ(ceac::util::percentile(ten, 0.99), 10.0);
  EXPECT_EQ(ceac::util::percentile(ten, 0.0), 1.0);
  EXPECT_EQ(ceac::util::percentile(ten, 1.0), 10.0);
  std::vector<double> hundred;
  for (int i = 100; i >= 1; --i) hundred.push_back(i);
  EXPECT_EQ(ceac::util::percentile(hundred, 0.99), 100.0);
  EXPECT_EQ(ceac::util::percentile(hundred, 0.5), 51.0);
  EXPECT_EQ(ceac::util::percentile({}, 0.5), 0.0);
}

TEST(SourceLock, FollowsTheConfiguredOrTheFirstSourceAndCountsTheOthers) {
  using ceac::util::SourceLock;
  SourceLock first;
  EXPECT_EQ(first.check("vive-back"), SourceLock::Verdict::kLockedNow);
  EXPECT_EQ(first.check("vive-back"), SourceLock::Verdict::kFollowed);
  EXPECT_EQ(first.check("intruder"), SourceLock::Verdict::kNewForeign);
  EXPECT_EQ(first.check("intruder"), SourceLock::Verdict::kForeign);
  EXPECT_FALSE(SourceLock::accepted(SourceLock::Verdict::kNewForeign));
  EXPECT_EQ(first.foreign(), 2u);
  EXPECT_EQ(first.source(), "vive-back");
  SourceLock configured("optitrack");
  EXPECT_EQ(configured.check("sim"), SourceLock::Verdict::kNewForeign);
  EXPECT_EQ(configured.check("optitrack"), SourceLock::Verdict::kLockedNow);
  EXPECT_EQ(configured.check("optitrack"), SourceLock::Verdict::kFollowed);
  EXPECT_EQ(configured.source(), "optitrack");
}

// A writer that copies the followed source id is not the followed source.
TEST(SourceLock, TheWritersIdentityIsPartOfTheSource) {
  using ceac::util::SourceLock;
  SourceLock lock;
  EXPECT_EQ(lock.check("vive-back", "guid-tracker", 0), SourceLock::Verdict::kLockedNow);
  EXPECT_EQ(lock.check("vive-back", "guid-copycat", 1), SourceLock::Verdict::kNewForeign);
  EXPECT_EQ(lock.check("vive-back", "guid-copycat", 2), SourceLock::Verdict::kForeign);
  EXPECT_EQ(lock.check("vive-back", "guid-tracker", 3), SourceLock::Verdict::kFollowed);
  EXPECT_EQ(lock.writer(), "guid-tracker");
  EXPECT_EQ(lock.foreign(), 2u);
}

// A source that went silent is released after the release time, and only then.
TEST(SourceLock, ASilentSourceIsReleasedAfterTheReleaseTime) {
  using ceac::util::SourceLock;
  SourceLock lock({}, 1000);
  EXPECT_EQ(lock.check("stray", "w1", 0), SourceLock::Verdict::kLockedNow);
  EXPECT_EQ(lock.check("stray", "w1", 500), SourceLock::Verdict::kFollowed);
  // The real tracker while the stray one is still talking (500 ns ago): refused.
  EXPECT_EQ(lock.check("vive-back", "w2", 1400), SourceLock::Verdict::kNewForeign);
  // The stray one silent for 1001 ns: released, the next source heard is followed.
  EXPECT_EQ(lock.check("vive-back", "w2", 1501), SourceLock::Verdict::kSwitched);
  EXPECT_TRUE(SourceLock::accepted(SourceLock::Verdict::kSwitched));
  EXPECT_EQ(lock.source(), "vive-back");
  EXPECT_EQ(lock.switches(), 1u);
  // The stray one back: foreign, worth a log line again.
  EXPECT_EQ(lock.check("stray", "w1", 1600), SourceLock::Verdict::kNewForeign);
  // A configured id is never released to another id, only to another writer of it (a
  // restarted tracker).
  SourceLock configured("vive-back", 1000);
  EXPECT_EQ(configured.check("vive-back", "old", 0), SourceLock::Verdict::kLockedNow);
  EXPECT_EQ(configured.check("other", "x", 5000), SourceLock::Verdict::kNewForeign);
  EXPECT_EQ(configured.check("vive-back", "restarted", 5000), SourceLock::Verdict::kSwitched);
  // Release off (0): never.
  SourceLock never;
  never.check("a", "w", 0);
  EXPECT_FALSE(SourceLock::accepted(never.check("b", "w", 1'000'000'000'000)));
}

TEST(Names, SafeFileNamesStayInTheirFolder) {
  using ceac::util::is_safe_file_name;
  for (const char* ok : {"P03", "natural-drawing-small-FAST-1", "r1.v2"})
    EXPECT_TRUE(is_safe_file_name(ok)) << ok;
  for (const char* bad : {"", "../x", "a/b", "..", ".hidden", "a..b", "sp ace"})
    EXPECT_FALSE(is_safe_file_name(bad)) << bad;
  EXPECT_FALSE(is_safe_file_name(std::string(129, 'a')));
}

// ---- InboundQueue / Doorbell: the callback -> loop hand-off of every service.
#include <limits>
#include <thread>

#include "util/inbound_queue.hpp"

TEST(InboundQueue, DrainsInOrderAndEmpties) {
  ceac::util::InboundQueue<int> q(4);
  for (int i = 1; i <= 3; ++i) EXPECT_TRUE(q.push(i));
  std::vector<int> out;
  EXPECT_EQ(q.drain(out), 3u);
  EXPECT_EQ(out, (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(q.size(), 0u);
  out.clear();
  EXPECT_EQ(q.drain(out), 0u);
  EXPECT_TRUE(out.empty());
}

TEST(InboundQueue, AFloodDropsTheOldestAndCountsThem) {
  ceac::util::InboundQueue<int> q(3);
  bool all_kept = true;
  for (int i = 1; i <= 10; ++i) all_kept = q.push(i) && all_kept;
  EXPECT_FALSE(all_kept);
  EXPECT_EQ(q.dropped(), 7u);
  EXPECT_EQ(q.pushed(), 10u);
  std::vector<int> out;
  q.drain(out);
  EXPECT_EQ(out, (std::vector<int>{8, 9, 10}));  // the newest survive, still in order
  // The ring wraps correctly after a drain.
  q.push(11);
  q.push(12);
  out.clear();
  q.drain(out);
  EXPECT_EQ(out, (std::vector<int>{11, 12}));
}

TEST(InboundQueue, ZeroCapacityIsRefused) {
  EXPECT_THROW(ceac::util::InboundQueue<int>(0), std::invalid_argument);
}

TEST(Doorbell, ARingBeforeTheWaitIsNotLost) {
  ceac::util::Doorbell bell;
  ceac::util::InboundQueue<int> q(2, &bell);
  q.push(1);
  EXPECT_TRUE(bell.wait_for(std::chrono::seconds(0)));
  EXPECT_FALSE(bell.wait_for(std::chrono::milliseconds(1)));  // cleared by the first wait
}

TEST(Doorbell, APushFromAnotherThreadWakesTheWaiter) {
  ceac::util::Doorbell bell;
  ceac::util::InboundQueue<int> q(2, &bell);
  std::thread producer([&] { q.push(42); });
  EXPECT_TRUE(bell.wait_for(std::chrono::seconds(10)));
  producer.join();
  std::vector<int> out;
  q.drain(out);
  EXPECT_EQ(out, std::vector<int>{42});
}

// ---- Status / Expected: the error idiom of recoverable failures.
#include "util/status.hpp"

TEST(Status, OkOrAReason) {
  const ceac::util::Status ok;
  EXPECT_TRUE(ok.ok());
  EXPECT_TRUE(static_cast<bool>(ok));
  EXPECT_EQ(ok.message(), "");
  const auto bad = ceac::util::error_status("port /dev/ttyX: no such device");
  EXPECT_FALSE(bad.ok());
  EXPECT_EQ(bad.message(), "port /dev/ttyX: no such device");
  EXPECT_EQ(bad.context("elbow activate").message(),
            "elbow activate: port /dev/ttyX: no such device");
  EXPECT_TRUE(ok.context("elbow activate").ok());
}

TEST(Expected, HoldsAValueOrTheStatus) {
  ceac::util::Expected<double> v = 12.5;
  ASSERT_TRUE(v.ok());
  EXPECT_DOUBLE_EQ(*v, 12.5);
  ceac::util::Expected<double> e = ceac::util::error_status("encoder read timed out");
  EXPECT_FALSE(e.ok());
  EXPECT_EQ(e.status().message(), "encoder read timed out");
  EXPECT_DOUBLE_EQ(e.value_or(-1.0), -1.0);
  // An ok Status without a value is refused, never turned into a value.
  ceac::util::Expected<int> wrong = ceac::util::Status();
  EXPECT_FALSE(wrong.ok());
  EXPECT_NE(wrong.status().message().find("without a value"), std::string::npos);
}

// util::QueueDelay: the wait of a sample on its way, from two unsynchronised clocks.
TEST(QueueDelay, TheClockOffsetCancelsAndABacklogShowsItsAge) {
  constexpr int64_t kMs = 1'000'000;
  ceac::util::QueueDelay q(2'000 * kMs);
  const int64_t offset = 123'456'789'000;  // the sender's clock is far from ours
  int64_t t = 10'000 * kMs;
  EXPECT_EQ(q.extra_ns(t, t - offset - 1 * kMs), 0);  // the first sample: nothing to compare
  for (int i = 0; i < 100; ++i) {
    t += 10 * kMs;
    // 1-3 ms of jitter on the way: at most 2 ms above the smallest.
    EXPECT_LE(q.extra_ns(t, t - offset - (1 + i % 3) * kMs), 2 * kMs) << i;
  }
  // A 1 s stall: the samples sent meanwhile arrive together, oldest first.
  const int64_t sent0 = t;
  t += 1'000 * kMs;
  for (int i = 1; i <= 100; ++i) {
    const int64_t extra = q.extra_ns(t, sent0 + int64_t{i} * 10 * kMs - offset - 1 * kMs);
    EXPECT_NEAR(static_cast<double>(extra), static_cast<double>((1'000 - 10 * i) * kMs), 3.0 * kMs)
        << i;
  }
  EXPECT_EQ(q.extra_ns(t, 0), 0);  // unknown stamp: not judged
}

TEST(QueueDelay, AClockStepThatLengthensDelaysIsForgivenWithinTwoWindows) {
  constexpr int64_t kMs = 1'000'000;
  ceac::util::QueueDelay q(2'000 * kMs);
  int64_t t = 0, sent = 5'000 * kMs;
  for (int i = 0; i < 100; ++i, t += 10 * kMs, sent += 10 * kMs) q.extra_ns(t, sent);
  sent -= 500 * kMs;  // the sender's clock steps back 0.5 s: every delay is 0.5 s longer
  int64_t first_on_time_ms = -1;
  for (int i = 0; i < 600; ++i, t += 10 * kMs, sent += 10 * kMs) {
    if (q.extra_ns(t, sent) < 50 * kMs && first_on_time_ms < 0) first_on_time_ms = int64_t{i} * 10;
  }
  EXPECT_GT(first_on_time_ms, 0);      // judged late at first...
  EXPECT_LE(first_on_time_ms, 4'000);  // ...and on time again within two windows
  // A step forward (shorter delays) lowers the minimum at once.
  sent += 800 * kMs;
  EXPECT_EQ(q.extra_ns(t, sent), 0);
  // Garbage stamps at the ends of int64 do not overflow.
  EXPECT_GE(q.extra_ns(t, std::numeric_limits<int64_t>::min()), 0);
  EXPECT_GE(q.extra_ns(t, std::numeric_limits<int64_t>::max()), 0);
  q.reset();
  EXPECT_EQ(q.extra_ns(t + 10 * kMs, sent + 10 * kMs), 0);
}
