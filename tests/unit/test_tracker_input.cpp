// Tracker input: the lab's row format, validation by kind, simulated profiles; the E-TWO model.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "elbow/elbow_limits_config.hpp"
#include "elbow/elbow_supervisor.hpp"
#include "elbow/sim_elbow.hpp"
#include "kinematics/trunk_angle.hpp"
#include "status_testing.hpp"
#include "support.hpp"
#include "tracker/calibration_store.hpp"
#include "tracker/pose.hpp"
#include "tracker/sources.hpp"

using ceac::test::IsOk;

using namespace ceac::hw;

TEST(PoseRow, ParsesTheLabLayout) {
  auto p = parse_pose_row("17,12.5,0.1,1.4,-0.2,0.9998,-0.0175,0,0");
  ASSERT_TRUE(p);
  EXPECT_EQ(p->index, 17u);
  EXPECT_DOUBLE_EQ(p->device_time_s, 12.5);
  EXPECT_DOUBLE_EQ(p->position_m[2], -0.2);
  EXPECT_DOUBLE_EQ(p->q_wxyz[1], -0.0175);
  EXPECT_FALSE(parse_pose_row("1,2,3"));
  EXPECT_FALSE(parse_pose_row("a,b,c,d,e,f,g,h,i"));
  EXPECT_FALSE(parse_pose_row("1,2,3,4,5,6,7,8,9,10"));
  EXPECT_FALSE(parse_pose_row(std::string(600, '1')));
  for (const std::string bad : {"1,2,3", "a,b,c,d,e,f,g,h,i", ",1,2,3,4,5,6,7,8"}) {
    const auto r = parse_pose_row(bad);
    EXPECT_FALSE(r.status().ok()) << bad;
    EXPECT_FALSE(r.status().message().empty()) << bad;  // says why, for the log
  }
  auto rows = split_rows("1,2\r\n\n3,4\n");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0], "1,2");
}

// These rows carry no arrival time, so no age: the age check is PoseValidator.Rows*'s and
// ARowStampedAhead*'s.
PoseValidator without_age_check() {
  PoseValidatorConfig c;
  c.max_age_s = 0.0;
  return PoseValidator(c);
}

TEST(PoseValidator, RejectsEachKind) {
  PoseValidator v = without_age_check();
  auto good = *parse_pose_row("0,1.0,0,1.4,0,1,0,0,0");
  EXPECT_FALSE(v.check(good));
  auto nan = *parse_pose_row("1,1.01,nan,1.4,0,1,0,0,0");
  EXPECT_EQ(v.check(nan), Rejection::kNonFinite);
  auto degenerate = *parse_pose_row("1,1.02,0,1.4,0,0,0,0,0");
  EXPECT_EQ(v.check(degenerate), Rejection::kDegenerateQuaternion);
  auto back = *parse_pose_row("1,0.5,0,1.4,0,1,0,0,0");
  EXPECT_EQ(v.check(back), Rejection::kTimeBackwards);
  auto jump = *parse_pose_row("1,1.03,2.0,1.4,0,1,0,0,0");
  EXPECT_EQ(v.check(jump), Rejection::kJump);
  // A relocalisation: accepted once the new pose has held for the hold-off (0.25 s), so that
  // the controller sees a gap longer than its max_dt and re-seeds.
  auto after = *parse_pose_row("1,1.04,2.01,1.4,0,1,0,0,0");
  EXPECT_EQ(v.check(after), Rejection::kJump);
  auto held = *parse_pose_row("1,1.29,2.01,1.4,0,1,0,0,0");
  EXPECT_FALSE(v.check(held));
  auto turn = *parse_pose_row("1,1.30,2.01,1.4,0,0.7071,0.7071,0,0");  // 90 deg in one sample
  EXPECT_EQ(v.check(turn), Rejection::kJump);
  // Back at the pose before that glitch: accepted at once; |q| = 1.01 is normalised.
  auto slightly = *parse_pose_row("1,1.31,2.01,1.4,0,1.01,0,0,0");
  EXPECT_FALSE(v.check(slightly));
  EXPECT_NEAR(slightly.q_wxyz[0], 1.0, 1e-12);
  auto resent = slightly;
  EXPECT_EQ(v.check(resent), Rejection::kDuplicate);  // a datagram sent twice
}

// The independent probe of 18 Dec: rows each within max_jump_deg (30) but together no trunk's
// motion drove the elbow at full speed: 0 and 25 deg alternating at 90 Hz (2250 deg/s), and a
// ramp of 29 deg per row to 110 deg. A turn faster than max_rate_deg_s (360) between rows is a
// jump; a fast but real trunk movement (150 deg/s) is not.
TEST(PoseValidator, TurnsNoTrunkCanMakeAreJumpsAndFastRealOnesAreNot) {
  auto about_x = [](double t, double deg) {
    const double h = deg * M_PI / 360.0;
    return *parse_pose_row("0," + std::to_string(t) + ",0,1.4,0," + std::to_string(std::cos(h)) +
                           "," + std::to_string(std::sin(h)) + ",0,0");
  };
  {
    PoseValidator v = without_age_check();
    int accepted_leaning = 0;
    for (int i = 0; i < 90; ++i) {
      auto p = about_x(100.0 + i / 90.0, i % 2 ? 25.0 : 0.0);
      const auto r = v.check(p);
      if (i % 2) {
        EXPECT_EQ(r, Rejection::kJump) << i;
      }
      accepted_leaning += (i % 2 && !r) ? 1 : 0;
    }
    EXPECT_EQ(accepted_leaning, 0);
  }
  {
    PoseValidator v = without_age_check();
    auto upright = about_x(200.0, 0.0);
    ASSERT_FALSE(v.check(upright));
    for (int i = 1; i <= 4; ++i) {  // 29 deg per row, up to 116 deg: all refused
      auto p = about_x(200.0 + i / 90.0, 29.0 * i);
      EXPECT_EQ(v.check(p), Rejection::kJump) << i;
    }
  }
  {
    PoseValidator v = without_age_check();
    for (int i = 0; i < 90; ++i) {  // 150 deg/s for 0.6 s, then held: all accepted
      auto p = about_x(300.0 + i / 90.0, std::fmin(150.0 * i / 90.0, 90.0));
      EXPECT_FALSE(v.check(p)) << i;
    }
  }
  {
    PoseValidatorConfig off;
    off.max_age_s = 0.0;
    off.max_rate_deg_s = 0.0;  // the rate check off: only max_jump_deg
    PoseValidator v(off);
    auto a = about_x(400.0, 0.0), b = about_x(400.0 + 1.0 / 90, 25.0);
    EXPECT_FALSE(v.check(a));
    EXPECT_FALSE(v.check(b));
  }
}

// Found in review: one bad time stamp, or a tracker PC whose clock reset, made every later pose
// "time going backwards" for good (the sender tool's --loop did it on its own each lap).
TEST(PoseValidator, RecoversFromAClockResetAndIgnoresALoneBadTimeStamp) {
  PoseValidator v;
  auto row = [](double t) {
    return *parse_pose_row("0," + std::to_string(t) + ",0,1.4,0,1,0,0,0");
  };
  for (int i = 0; i < 10; ++i) {
    auto p = row(1000.0 + 0.011 * i);
    p.arrival_mono_ns = 5'000'000'000 + (int64_t{i} * 11'000'000);
    ASSERT_FALSE(v.check(p));
  }
  auto outlier = row(1e12);  // one wild time stamp: refused, and the stream goes on
  outlier.arrival_mono_ns = 5'105'000'000;
  EXPECT_EQ(v.check(outlier), Rejection::kTimeJump);
  auto next = row(1000.11);  // the stream's next row, on its pace
  next.arrival_mono_ns = 5'110'000'000;
  EXPECT_FALSE(v.check(next));
  // The clock resets to 0 (the sender restarted: the old base has gone quiet for 0.2 s): three
  // consistent samples establish the new base.
  auto a = row(0.0), b = row(0.011), c = row(0.022), d = row(0.033);
  int64_t at = next.arrival_mono_ns + 200'000'000;
  for (auto* p : {&a, &b, &c, &d}) p->arrival_mono_ns = (at += 11'000'000);
  EXPECT_EQ(v.check(a), Rejection::kTimeBackwards);
  EXPECT_EQ(v.check(b), Rejection::kTimeBackwards);
  EXPECT_FALSE(v.check(c));
  EXPECT_FALSE(v.check(d));
}

// Issue 16, finding 9: an index of -4e18 or 2^64 was read as 0.
TEST(PoseRow, AnIndexThatIsNotAUint64IsRefusedByName) {
  for (const std::string bad :
       {"-4e18", "18446744073709551616", "1.5", "-1", "1e3", "0x10", "+7"}) {
    Rejection kind = Rejection::kUnparsable;
    const auto r = parse_pose_row(bad + ",1.0,0,1.4,0,1,0,0,0", &kind);
    EXPECT_FALSE(r) << bad;
    EXPECT_EQ(kind, Rejection::kBadIndex) << bad;
  }
  Rejection kind = Rejection::kBadIndex;
  const auto max = parse_pose_row("18446744073709551615,1.0,0,1.4,0,1,0,0,0", &kind);
  ASSERT_TRUE(max);
  EXPECT_EQ(max->index, 18446744073709551615u);
  EXPECT_EQ(kind, Rejection::kUnparsable);  // untouched meaning: not an index problem
  EXPECT_STREQ(to_string(Rejection::kBadIndex), "rejected_index");
}

namespace {
PoseSample at(double device_t, int64_t arrival_mono_ns) {
  PoseSample p = *parse_pose_row("0,1.0,0,1.4,0,1,0,0,0");
  p.device_time_s = device_t;
  p.arrival_mono_ns = arrival_mono_ns;
  return p;
}
}  // namespace

// Issue 16, finding 7: rows queued during a stall (of this process, or of the link) are old by
// their device time against arrival, without any clock synchronisation.
TEST(PoseValidator, RowsOlderThanTheBoundAreRefusedAfterAStall) {
  PoseValidator v;                   // max_age_s 0.05
  const int64_t t0 = 7'000'000'000;  // our monotonic clock; the sender's is 1000 s
  // A live stream with 1-3 ms of jitter on the link.
  for (int i = 0; i < 100; ++i) {
    auto p = at(1000.0 + 0.01 * i, t0 + (int64_t{i} * 10'000'000) + (int64_t{i % 3} * 1'000'000));
    ASSERT_FALSE(v.check(p, p.arrival_mono_ns + 100'000)) << i;
  }
  // Link down for 1 s; then 100 queued rows arrive at once.
  const int64_t burst = t0 + 2'000'000'000;
  int stale = 0, fresh = 0;
  for (int i = 100; i < 200; ++i) {
    auto p = at(1000.0 + 0.01 * i, burst + (int64_t{i - 100} * 10'000));
    const auto r = v.check(p, p.arrival_mono_ns);
    (r == Rejection::kStale ? stale : fresh) += 1;
    if (!r) {
      EXPECT_GE(i, 196) << "a row older than 50 ms passed";
    }
  }
  EXPECT_GE(stale, 95);
  // This process stalled (rows stamped by the kernel on arrival, handled 1 s later): also old.
  auto late = at(1000.0 + 0.01 * 210, burst + 100'000'000);
  EXPECT_EQ(v.check(late, late.arrival_mono_ns + 1'000'000'000), Rejection::kStale);
  auto live = at(1000.0 + 0.01 * 211, burst + 110'000'000);
  EXPECT_FALSE(v.check(live, live.arrival_mono_ns + 1'000'000));
}

// Another sender followed (UdpSource's switch): its clock's offset to ours is its own. Rows
// 1 s "later" against the last sender's offset are not old once the clock is forgotten.
TEST(PoseValidator, ANewSendersClockIsNotJudgedByTheLastOnes) {
  const int64_t t0 = 7'000'000'000;
  auto feed = [&](PoseValidator& v, bool forget) {
    for (int i = 0; i < 50; ++i) {
      auto p = at(1000.0 + 0.01 * i, t0 + int64_t{i} * 10'000'000);
      EXPECT_FALSE(v.check(p, p.arrival_mono_ns)) << i;
    }
    // Silent 1.5 s; the next sender's clock continues from the last device time.
    if (forget) v.forget_clock();
    int stale = 0;
    for (int i = 50; i < 100; ++i) {
      auto p = at(1000.0 + 0.01 * i, t0 + 1'500'000'000 + int64_t{i} * 10'000'000);
      stale += v.check(p, p.arrival_mono_ns) == Rejection::kStale;
    }
    return stale;
  };
  PoseValidator kept, forgotten;
  EXPECT_EQ(feed(kept, false), 50) << "without forgetting, every row looks 1.5 s old";
  EXPECT_EQ(feed(forgotten, true), 0);
}

TEST(AgeEstimator, FollowsASenderClockThatDriftsWithinTheAllowance) {
  AgeEstimator age(500.0);
  // The sender's clock runs 200 ppm slow for an hour: ages stay near zero.
  double worst = 0;
  for (int i = 0; i < 360000; ++i) {
    const int64_t arrival = 1'000'000'000 + static_cast<int64_t>(i) * 10'000'000;
    const double device = i * 0.01 * (1.0 - 200e-6);
    worst = std::max(worst, age.observe(device, arrival, arrival).age_s);
  }
  EXPECT_LT(worst, 0.005);
}

// Issue 16, finding 8: three old rows in consistent order passed as "a new time base".
TEST(PoseValidator, ReplaysOlderThanTheLiveStreamNeverBecomeItsTimeBase) {
  PoseValidator v;
  const int64_t t0 = 9'000'000'000;
  int accepted_old = 0;
  for (int i = 0; i < 300; ++i) {
    const int64_t now = t0 + static_cast<int64_t>(i) * 11'000'000;
    auto live = at(500.0 + 0.011 * i, now);
    ASSERT_FALSE(v.check(live, now)) << "live row " << i;
    // Between two live rows: three replayed rows of a second ago, in consistent order.
    for (int k = 0; k < 3; ++k) {
      auto old = at(499.0 + 0.011 * i + 0.001 * k, now + (int64_t{k + 1} * 1'000'000));
      if (!v.check(old, old.arrival_mono_ns)) ++accepted_old;
    }
  }
  EXPECT_EQ(accepted_old, 0);
}

// Independent probe (19 Dec): one row stamped 0.1 s ahead lowered the minimum offset, and every
// live row after it was refused as stale for ~100 s; the same row with a 25 deg lean passed
// the rate check (its claimed time gap widened it) and drove the elbow.
namespace {
PoseSample leaning(double device_t, int64_t arrival_mono_ns, double lean_deg) {
  PoseSample p = at(device_t, arrival_mono_ns);
  const double h = lean_deg * M_PI / 360.0;
  p.q_wxyz = {std::cos(h), -std::sin(h), 0.0, 0.0};
  return p;
}
// A live 90 Hz stream from sample `from` to `to` (exclusive), 1 ms link latency, on a sender
// clock that is `clock_step_s` off the one it started on; counts the refusals.
int feed_live(PoseValidator& v, int from, int to, double clock_step_s = 0.0) {
  constexpr int64_t kT0 = 3'000'000'000;
  int refused = 0;
  for (int i = from; i < to; ++i) {
    const int64_t arrival = kT0 + int64_t{i} * 11'111'111 + 1'000'000;
    auto p = at(200.0 + i / 90.0 + clock_step_s, arrival);
    refused += v.check(p, arrival) ? 1 : 0;
  }
  return refused;
}
}  // namespace

TEST(PoseValidator, ARowStampedAheadIsRefusedAndTheStreamGoesOn) {
  for (const double ahead_s : {0.03, 0.1, 0.5, 4.0}) {
    PoseValidator v;
    ASSERT_EQ(feed_live(v, 0, 100), 0);
    // Between rows 99 and 100: one row stamped ahead, leaning 25 deg.
    const int64_t arrival = 3'000'000'000 + 99 * int64_t{11'111'111} + 6'000'000;
    auto early = leaning(200.0 + 99 / 90.0 + ahead_s, arrival, 25.0);
    EXPECT_TRUE(v.check(early, arrival)) << ahead_s << " s ahead was accepted";
    EXPECT_EQ(feed_live(v, 100, 1000), 0) << ahead_s << " s ahead shut the live stream out";
  }
}

TEST(PoseValidator, ASenderClockSteppedForwardIsFollowedAfterThreeRows) {
  PoseValidator v;
  ASSERT_EQ(feed_live(v, 0, 100), 0);
  EXPECT_EQ(feed_live(v, 100, 1000, 0.5), 2);  // rebase_samples - 1 rows, then the new relation
}

TEST(PoseValidator, ASenderClockSetBackIsFollowedOnceTheStreamCatchesUp) {
  for (const double back_s : {0.03, 0.065, 0.08, 0.3}) {
    PoseValidator v;
    ASSERT_EQ(feed_live(v, 0, 100), 0);
    // Rows behind the base are refused (backwards) until the stream passes it, or until the
    // rebase; none is refused after that, in particular not as stale.
    const int refused = feed_live(v, 100, 1000, -back_s);
    EXPECT_LE(refused, static_cast<int>(std::ceil(back_s * 90.0)) + 1) << back_s;
    EXPECT_EQ(feed_live(v, 1000, 1100, -back_s), 0) << back_s;
  }
}

TEST(SenderFilter, AddressesAndNetworks) {
  auto f = SenderFilter::parse({"10.0.0.5", "192.168.1.0/24"});
  ASSERT_TRUE(f);
  auto be = [](const char* ip) {
    in_addr a{};
    inet_pton(AF_INET, ip, &a);
    return a.s_addr;
  };
  EXPECT_TRUE(f->allows(be("10.0.0.5")));
  EXPECT_FALSE(f->allows(be("10.0.0.6")));
  EXPECT_TRUE(f->allows(be("192.168.1.77")));
  EXPECT_FALSE(f->allows(be("192.168.2.1")));
  EXPECT_FALSE(f->loopback_only());
  EXPECT_TRUE(SenderFilter::parse({"127.0.0.0/8"})->loopback_only());
  EXPECT_TRUE(SenderFilter::parse({"0.0.0.0/0"})->allows(be("8.8.8.8")));
  for (const std::vector<std::string>& bad :
       {std::vector<std::string>{}, {"10.0.0.1/33"}, {"host.lab"}, {"10.0.0.0/"}})
    EXPECT_FALSE(SenderFilter::parse(bad));
}

namespace {
struct LocalSender {
  explicit LocalSender(const char* from_ip) {
    fd = socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    inet_pton(AF_INET, from_ip, &a.sin_addr);
    if (bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0)
      throw std::runtime_error(std::string("cannot bind a UDP socket to ") + from_ip);
  }
  ~LocalSender() { close(fd); }
  void send(int port, const std::string& d) const {
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(static_cast<uint16_t>(port));
    inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
    sendto(fd, d.data(), d.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to));
  }
  int fd;
};
}  // namespace

// Issue 16, finding 9: the drain limit counted datagrams (64 KiB datagrams of short rows held
// valid rows back), and any host could send.
TEST(UdpSource, TheDrainLimitCountsRowsAndSendersAreFiltered) {
  UdpOptions o;
  o.port = 23791;
  o.allowed_senders = {"127.0.0.2"};
  auto source = make_udp_source(o);
  LocalSender good("127.0.0.2"), intruder("127.0.0.1");
  std::string rows60, rows65;
  for (int i = 0; i < 60; ++i) rows60 += std::to_string(i) + ",1.0,0,1.4,0,1,0,0,0\n";
  rows65 = rows60;
  for (int i = 0; i < 5; ++i) rows65 += "1,2\n";
  for (int i = 0; i < 10; ++i) good.send(o.port, rows60);
  good.send(o.port, rows65);
  intruder.send(o.port, "1,1.0,0,1.4,0,1,0,0,0");
  std::vector<SourceEvent> events;
  size_t polls = 0, rows = 0, too_many = 0, sender = 0;
  while (polls < 20 && rows + too_many + sender < 600 + 2) {
    events.clear();
    source->poll(100, events);
    ++polls;
    EXPECT_LE(events.size(), 256u + 60u) << "one poll handled more than its row budget";
    for (const auto& e : events) {
      if (e.pose)
        ++rows;
      else if (e.kind == Rejection::kTooManyRows)
        ++too_many;
      else if (e.kind == Rejection::kSender)
        ++sender;
    }
  }
  EXPECT_EQ(rows, 600u);
  EXPECT_EQ(too_many, 1u);
  EXPECT_EQ(sender, 1u);
  EXPECT_GE(polls, 3u);
}

// A second sender on the port (a stray simulator, a second reader on the tracker PC) mixed
// its clock and its trunk into the stream: every row of one of them looked old, or the elbow
// followed both. One sender is followed; another's datagrams are refused whole until the
// followed one has been silent for sender_release_s, and garbage cannot take the lock.
TEST(UdpSource, OneSenderIsFollowedUntilItIsSilent) {
  UdpOptions o;
  o.port = 23793;
  o.sender_release_s = 0.2;
  auto source = make_udp_source(o);
  LocalSender stranger("127.0.0.1"), first("127.0.0.1"), second("127.0.0.1");
  auto row = [](int i) {
    return std::to_string(i) + "," + std::to_string(i * 0.011) + ",0,1.4,0,1,0,0,0";
  };
  std::vector<SourceEvent> events;
  auto poll_all = [&](size_t want) {
    events.clear();
    for (int k = 0; k < 50 && events.size() < want; ++k) source->poll(20, events);
  };
  stranger.send(o.port, "not,a,row");  // garbage first: no lock
  first.send(o.port, row(1));
  second.send(o.port, row(2));
  first.send(o.port, row(3));
  poll_all(4);
  ASSERT_EQ(events.size(), 4u);
  EXPECT_FALSE(events[0].pose);
  EXPECT_EQ(events[0].kind, Rejection::kUnparsable);
  ASSERT_TRUE(events[1].pose);
  EXPECT_EQ(events[1].pose->index, 1u);
  EXPECT_TRUE(events[1].new_sender.empty()) << "the first sender is not a switch";
  ASSERT_FALSE(events[2].pose);
  EXPECT_EQ(events[2].kind, Rejection::kOtherSender);
  EXPECT_NE(events[2].pose.status().message().find("following 127.0.0.1:"), std::string::npos)
      << events[2].pose.status().message();
  ASSERT_TRUE(events[3].pose);
  EXPECT_EQ(events[3].pose->index, 3u);
  // Garbage while a sender is followed: another sender's is that sender's (an independent probe
  // found 4000 such datagrams counted as the followed link's rejected_unparsable), the followed
  // sender's own is its link's noise.
  stranger.send(o.port, "not,a,row");
  first.send(o.port, "not,a,row");
  poll_all(2);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].kind, Rejection::kOtherSender);
  EXPECT_EQ(events[1].kind, Rejection::kUnparsable);

  // The followed sender silent past the release: the next one heard is followed, flagged.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  second.send(o.port, row(4));
  first.send(o.port, row(5));
  poll_all(2);
  ASSERT_EQ(events.size(), 2u);
  ASSERT_TRUE(events[0].pose);
  EXPECT_EQ(events[0].pose->index, 4u);
  EXPECT_NE(events[0].new_sender.find("127.0.0.1:"), std::string::npos);
  EXPECT_FALSE(events[1].pose);
  EXPECT_EQ(events[1].kind, Rejection::kOtherSender);
  EXPECT_STREQ(to_string(Rejection::kOtherSender), "rejected_other_sender");
}

TEST(UdpSource, AReleaseTimeThatIsNotPositiveIsRefused) {
  UdpOptions o;
  o.port = 23795;
  for (const double bad : {0.0, -1.0, std::nan(""), 1e9}) {
    o.sender_release_s = bad;
    EXPECT_THROW(make_udp_source(o), std::invalid_argument) << bad;
  }
}

namespace {
/// A recording of `rows` rows, `step_s` apart, as dir/name.
std::string write_recording(const ceac::test::TempDir& dir, const std::string& name, int rows,
                            double step_s) {
  std::string file = dir.file(name);
  std::ofstream out(file);
  out << "time,qw,qx,qy,qz\n";
  for (int i = 0; i < rows; ++i) out << 10.0 + i * step_s << ",1,0,0,0\n";
  return file;
}
std::string csv_error(const std::string& file, double speed, bool loop) {
  try {
    make_csv_source(file, speed, loop);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}
}  // namespace

// A loop that takes no time replays laps as fast as the CPU goes, forever: refused at start-up.
TEST(CsvSource, ALoopThatTakesNoTimeIsRefused) {
  const ceac::test::TempDir dir;
  const std::string still = write_recording(dir, "still.csv", 3, 0.0);
  const std::string moving = write_recording(dir, "moving.csv", 3, 0.05);
  EXPECT_NE(csv_error(still, 1.0, true).find("span some time"), std::string::npos);
  EXPECT_NE(csv_error(moving, 0.0, true).find("speed > 0"), std::string::npos);
  EXPECT_NE(csv_error(moving, -2.0, true).find("speed > 0"), std::string::npos);
  // Played once, either is a finite replay.
  EXPECT_EQ(csv_error(still, 1.0, false), "");
  EXPECT_EQ(csv_error(moving, 0.0, false), "");
  EXPECT_EQ(csv_error(moving, 1.0, true), "");
}

// The next lap's first row is due one gap (10 ms of recording) after this lap's last, on the
// recording's clock and on the wall clock alike.
TEST(CsvSource, LapsFollowEachOtherInTime) {
  const ceac::test::TempDir dir;
  const std::string file = write_recording(dir, "lap.csv", 3, 0.02);  // 10.00, 10.02, 10.04 s
  auto source = make_csv_source(file, 1.0, true);
  std::vector<SourceEvent> events;
  for (int polls = 0; events.size() < 7 && polls < 1000; ++polls) source->poll(20, events);
  ASSERT_GE(events.size(), 7u);
  std::vector<PoseSample> rows;
  for (const auto& e : events) {
    ASSERT_TRUE(e.pose.ok());
    rows.push_back(e.pose.value());
  }
  for (size_t i = 1; i < rows.size(); ++i)
    EXPECT_GT(rows[i].device_time_s, rows[i - 1].device_time_s);
  EXPECT_NEAR(rows[3].device_time_s - rows[2].device_time_s, 0.01, 1e-9);
  EXPECT_NEAR(rows[6].device_time_s - rows[0].device_time_s, 2 * 0.05, 1e-9);
  // Not sent before its time (a loaded machine only makes it later): the old code sent a new
  // lap's first row at once.
  EXPECT_GE(rows[3].arrival_mono_ns - rows[2].arrival_mono_ns, 9'000'000);
  EXPECT_GE(rows[6].arrival_mono_ns - rows[0].arrival_mono_ns, 99'000'000);
}

TEST(CalibrationStore, KeepsThePoseAndAnIdUniqueAcrossRestarts) {
  char pattern[] = "/tmp/ceac-cal-XXXXXX";
  const std::string dir = mkdtemp(pattern);
  const std::string file = dir + "/sub/tracker-vive-back.calibration";
  auto none = load_calibration(file);
  ASSERT_TRUE(none);
  EXPECT_FALSE(*none);
  StoredCalibration c;
  c.calibration_id = next_calibration_id(0, 1'765'000'000'123'000'000);
  EXPECT_EQ(c.calibration_id, 1'765'000'000u);
  c.source_id = "vive-back";
  c.q_wxyz = {std::cos(0.15), -std::sin(0.15), 0, 0};
  c.position_m = {0.1, 1.4, -0.2};
  c.request_id = 42;
  ASSERT_TRUE(save_calibration(file, c).ok());
  auto back = load_calibration(file);
  ASSERT_TRUE(back && *back);
  EXPECT_EQ((*back)->calibration_id, c.calibration_id);
  EXPECT_EQ((*back)->q_wxyz, c.q_wxyz);  // bit for bit: the same zero after a restart
  EXPECT_EQ((*back)->position_m, c.position_m);
  EXPECT_EQ((*back)->request_id, 42u);
  // Two in the same second, or a clock set back: still a new id.
  EXPECT_EQ(next_calibration_id(c.calibration_id, 1'765'000'000'500'000'000), c.calibration_id + 1);
  EXPECT_EQ(next_calibration_id(c.calibration_id, 1'000'000'000), c.calibration_id + 1);
  EXPECT_NE(next_calibration_id(0, 0), 0u);
  { std::ofstream(file) << "calibration_id: [\n"; }
  EXPECT_FALSE(load_calibration(file));  // exists but unusable: an error, not "none"
  std::filesystem::remove_all(dir);
}

TEST(CalibrationWatch, ConfirmsOnlyANewValidCalibrationOfItsSource) {
  CalibrationWatch w("vive-back");
  EXPECT_FALSE(w.heard());
  w.observe("other", 5, true, 1.0);
  EXPECT_FALSE(w.heard());
  w.observe("vive-back", 7, true, 3.0);
  ASSERT_TRUE(w.heard());
  w.requested();
  w.observe("vive-back", 7, true, 3.0);   // still the old one
  w.observe("vive-back", 8, false, 0.0);  // not valid
  w.observe("other", 9, true, 0.0);
  EXPECT_FALSE(w.confirmed());
  w.observe("vive-back", 9, true, 0.1);
  ASSERT_TRUE(w.confirmed());
  EXPECT_EQ(*w.confirmed(), 9u);
  EXPECT_EQ(w.before(), 7u);
}

TEST(SimSource, ProfilesAndPosesGiveTheIntendedFlexion) {
  SimProfile p;
  p.kind = "step";
  p.sway_deg = 0.0;
  p.start_s = 1.0;
  p.amplitude_deg = 12.0;
  p.period_s = 0.0;
  EXPECT_DOUBLE_EQ(sim_profile_deg(p, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(sim_profile_deg(p, 1.5), 12.0);
  p.kind = "ramp";
  p.ramp_deg_s = 4.0;
  EXPECT_DOUBLE_EQ(sim_profile_deg(p, 2.0), 4.0);
  EXPECT_DOUBLE_EQ(sim_profile_deg(p, 10.0), 12.0);
  ceac::kinematics::TrunkAngleEstimator est;
  auto upright = pose_for_flexion(0.0);
  est.calibrate(Eigen::Quaterniond(upright.q_wxyz[0], upright.q_wxyz[1], upright.q_wxyz[2],
                                   upright.q_wxyz[3]));
  auto bent = pose_for_flexion(23.0);
  EXPECT_NEAR(*est.flexion_deg(Eigen::Quaterniond(bent.q_wxyz[0], bent.q_wxyz[1], bent.q_wxyz[2],
                                                  bent.q_wxyz[3])),
              23.0, 1e-9);
  p.kind = "spiral";
  EXPECT_THROW(make_sim_source(p), std::invalid_argument);
}

TEST(EtwoModel, LagSaturationAndHardStops) {
  EtwoModelParams params;
  params.position_noise_deg = 0.0;
  params.initial_flexion_deg = 90.0;
  EtwoModel m(params);
  m.step(0.05, 30.0);  // one time constant: 63 % of the command
  EXPECT_NEAR(m.extension_velocity_deg_s(), 30.0 * (1 - std::exp(-1.0)), 1e-9);
  for (int i = 0; i < 200; ++i) m.step(0.005, -500.0);  // flexing against gravity: capped at 50
  EXPECT_NEAR(m.extension_velocity_deg_s(), -50.0, 1e-6);
  for (int i = 0; i < 2000; ++i) m.step(0.005, -50.0);
  EXPECT_DOUBLE_EQ(m.flexion_deg(), params.hard_max_flexion_deg);  // hard stop
  for (int i = 0; i < 4000; ++i) m.step(0.005, 60.0);
  EXPECT_DOUBLE_EQ(m.flexion_deg(), params.hard_min_flexion_deg);
}

namespace {
/// A noise-free simulated E-TWO on a manual clock (`now`, ns), configured, not yet active.
struct ManualSimElbow {
  explicit ManualSimElbow(double initial_flexion_deg = 90.0, ElbowLimits limits = {})
      : elbow(
            params(initial_flexion_deg), [this] { return now; }, limits) {
    EXPECT_TRUE(IsOk(elbow.configure()));
  }
  static EtwoModelParams params(double initial_flexion_deg) {
    EtwoModelParams p;
    p.position_noise_deg = 0.0;
    p.initial_flexion_deg = initial_flexion_deg;
    return p;
  }
  int64_t now = 0;
  SimElbow elbow;
};
}  // namespace

TEST(SimElbow, FollowsCommandsThroughTheInterfaceAndStopsWhenDeactivated) {
  ManualSimElbow sim;
  int64_t& now = sim.now;
  SimElbow& elbow = sim.elbow;
  EXPECT_FALSE(elbow.write(10.0));  // not active yet
  ASSERT_TRUE(IsOk(elbow.activate()));
  ASSERT_TRUE(elbow.write(20.0));
  now += 1'000'000'000;
  ElbowReading r;
  ASSERT_TRUE(elbow.read(r));
  EXPECT_NEAR(r.flexion_deg, 90.0 - 20.0 * (1.0 - 0.05), 0.2);  // 1 s at 20 deg/s, minus the lag
  elbow.deactivate();
  const double at_stop = elbow.true_flexion_deg();
  now += 1'000'000'000;
  EXPECT_NEAR(elbow.true_flexion_deg(), at_stop, 1.1);  // only the lag's coast remains
  elbow.inject_fault(true);
  EXPECT_FALSE(elbow.read(r));
  EXPECT_TRUE(r.fault);
}

// The interface's promise: every backend enforces the limits on its own, the simulated one too
// (it used to accept write(1000) and drive the model into its hard stop).
TEST(SimElbow, EnforcesTheVelocityClampAndTheSoftRomOnItsOwn) {
  ManualSimElbow sim(70.0, ElbowLimits{30.0, 5.0, 135.0});
  int64_t& now = sim.now;
  SimElbow& elbow = sim.elbow;
  ASSERT_TRUE(IsOk(elbow.activate()));
  ASSERT_TRUE(elbow.write(1000.0));
  EXPECT_DOUBLE_EQ(elbow.commanded_deg_s(), 30.0);
  ASSERT_TRUE(elbow.write(-1000.0));
  EXPECT_DOUBLE_EQ(elbow.commanded_deg_s(), -30.0);
  // Extend into the 5 deg limit: the command is refused once the elbow is there.
  for (int i = 0; i < 1000; ++i) {
    ASSERT_TRUE(elbow.write(30.0));
    now += 5'000'000;
  }
  EXPECT_GE(elbow.true_flexion_deg(), 5.0);  // stopped at the soft limit, not the 0 deg stop
  EXPECT_LT(elbow.true_flexion_deg(), 5.5);
  ASSERT_TRUE(elbow.write(30.0));
  EXPECT_DOUBLE_EQ(elbow.commanded_deg_s(), 0.0);
  ASSERT_TRUE(elbow.write(-10.0));  // leaving the limit is allowed
  EXPECT_DOUBLE_EQ(elbow.commanded_deg_s(), -10.0);
}

// A failed write used to be only counted: a PWM output kept its last duty with enable=1. Now the
// motor is disabled at once, nothing is written while it is, and re-activation is retried.
TEST(ElbowSupervisor, AFailedWriteDisablesTheMotorUntilItCanBeReactivated) {
  ManualSimElbow sim;
  int64_t& now = sim.now;
  SimElbow& elbow = sim.elbow;
  ASSERT_TRUE(IsOk(elbow.activate()));
  ceac::hw::ElbowSupervisor supervisor(elbow, 500'000'000);
  ASSERT_TRUE(supervisor.write(20.0, now));
  EXPECT_DOUBLE_EQ(elbow.commanded_deg_s(), 20.0);

  elbow.inject_fault(true);  // the cable is pulled
  EXPECT_FALSE(supervisor.write(20.0, now));
  EXPECT_TRUE(supervisor.disabled());
  elbow.inject_fault(false);
  now += 100'000'000;
  EXPECT_FALSE(supervisor.service(now).reactivated);  // not yet due
  EXPECT_TRUE(supervisor.write(20.0, now));           // nothing written while disabled ...
  EXPECT_DOUBLE_EQ(elbow.commanded_deg_s(), 0.0);     // ... and the motor is off
  now += 500'000'000;
  EXPECT_TRUE(supervisor.service(now).reactivated);
  EXPECT_FALSE(supervisor.disabled());
  ASSERT_TRUE(supervisor.write(10.0, now));
  EXPECT_DOUBLE_EQ(elbow.commanded_deg_s(), 10.0);

  // Deactivated from another thread (the watchdog): the same path back.
  elbow.deactivate();
  supervisor.mark_deactivated();
  EXPECT_TRUE(supervisor.service(now).reactivated);
  ASSERT_TRUE(supervisor.write(5.0, now));
  EXPECT_DOUBLE_EQ(elbow.commanded_deg_s(), 5.0);
}

// The controller combined its top-level limits with a backend's own by overwriting the latter:
// a ROM narrowed for one participant under elbow.pwm.limits was silently lost.
TEST(ElbowLimits, TheTighterOfTwoSetsApplies) {
  const ElbowLimits top{50.0, 5.0, 135.0}, backend{40.0, 20.0, 150.0};
  const ElbowLimits t = tighter(top, backend, "limits and elbow.pwm.limits");
  EXPECT_DOUBLE_EQ(t.max_velocity_deg_s, 40.0);
  EXPECT_DOUBLE_EQ(t.min_flexion_deg, 20.0);
  EXPECT_DOUBLE_EQ(t.max_flexion_deg, 135.0);
  try {
    tighter(top, ElbowLimits{50.0, 140.0, 145.0}, "limits and elbow.pwm.limits");
    ADD_FAILURE() << "disjoint ROMs accepted";
  } catch (const ceac::util::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("elbow.pwm.limits"), std::string::npos) << e.what();
  }
}

// Finding 10 of issue 16: the simulated E-TWO coasted to 137.7 deg for a 135 deg limit (the
// limit was checked on the position only, with no braking margin for the motor's lag). Driven
// at full speed into either limit, it now stops inside the ROM.
TEST(SimElbow, FullSpeedIntoASoftLimitNeverPassesIt) {
  for (const double v : {-50.0, 50.0}) {
    ManualSimElbow sim(70.0, ElbowLimits{50.0, 5.0, 135.0});
    ASSERT_TRUE(IsOk(sim.elbow.activate()));
    double lowest = 1e9, highest = -1e9;
    for (int i = 0; i < 1000; ++i) {  // 5 s at 200 Hz: far enough to reach either limit
      ASSERT_TRUE(sim.elbow.write(v));
      sim.now += 5'000'000;
      lowest = std::min(lowest, sim.elbow.true_flexion_deg());
      highest = std::max(highest, sim.elbow.true_flexion_deg());
    }
    if (v < 0) {
      EXPECT_LE(highest, 135.0) << "flexing at 50 deg/s";
      EXPECT_GT(highest, 133.0);  // it got there
    } else {
      EXPECT_GE(lowest, 5.0) << "extending at 50 deg/s";
      EXPECT_LT(lowest, 7.0);
    }
  }
}
