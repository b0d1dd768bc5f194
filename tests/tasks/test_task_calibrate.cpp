// ceac-task --calibrate over DDS: raw pen frames held on each known point of the calibration
// screen, the process fits, writes screen_calibration.json / _points.csv into the session folder
// and exits 0; the recorded residual is that of the transform the frames were made with.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <chrono>
#include <thread>

#include "dds/endpoint.hpp"
#include "support.hpp"
#include "tasks/calibration.hpp"
#include "util/clock.hpp"

namespace cdds = ceac::dds;
namespace msg = ceac::msg;
using namespace std::chrono_literals;

TEST(TaskCalibrate, HeldPointsGiveARecordedResidualAndExitZero) {
  ceac::test::TempDir dir;
  const std::string session = dir.file("session");
  cdds::ParticipantOptions options;
  options.domain_id = ceac::test::test_domain(150);
  options.name = "test-calibrate";
  cdds::Participant participant(options);
  cdds::Writer<cdds::MocapFrameTopic> frames(participant);

  const pid_t pid = fork();
  if (pid == 0) {
    const std::string exe = ceac::test::bin("ceac-task"), d = std::to_string(options.domain_id);
    execl(exe.c_str(), exe.c_str(), "--domain", d.c_str(), "--headless", "--output",
          dir.file("out").c_str(), "--calibrate", session.c_str(), "--log-level", "warn",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  ASSERT_TRUE(ceac::test::eventually([&] { return frames.matched() > 0; }, 15s));

  Eigen::Isometry3d screen_to_mocap = Eigen::Isometry3d::Identity();
  screen_to_mocap.rotate(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
  screen_to_mocap.translation() = Eigen::Vector3d(0.8, 0.2, 0.75);
  int64_t t_ns = ceac::util::wall_ns();
  uint64_t n = 0;
  int status = 0;
  bool exited = false;
  auto send = [&](const Eigen::Vector2d& screen, int count) {
    for (int k = 0; k < count && !exited; ++k) {
      msg::MocapFrame f;
      f.source_id("sim");
      f.frame(++n);
      t_ns += 16'666'667;
      f.sample_time_ns(t_ns);
      f.publish_time_ns(ceac::util::wall_ns());
      const Eigen::Vector3d m = screen_to_mocap * Eigen::Vector3d(screen.x(), screen.y(), 0.0);
      f.pen_m({m.x(), m.y(), m.z()});
      f.pen_valid(true);
      frames.write(f);
      // Paced at the mocap rate: the frame topic keeps the newest sample only.
      std::this_thread::sleep_for(16ms);
      exited = waitpid(pid, &status, WNOHANG) == pid;
    }
  };
  for (const auto& p : ceac::tasks::default_calibration_targets()) send(p, 85);  // ~1.4 s each
  ASSERT_TRUE(exited || ceac::test::eventually(
                            [&] { return (exited = waitpid(pid, &status, WNOHANG) == pid); }, 10s))
      << "ceac-task --calibrate did not finish";
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  const std::string json =
      ceac::test::read_file(session + "/" + ceac::tasks::kCalibrationRecordFile);
  EXPECT_NE(json.find("\"accepted\": true"), std::string::npos) << json;
  EXPECT_NE(json.find("\"points\": 6"), std::string::npos) << json;
  const auto points =
      ceac::tasks::load_calibration_points(session + "/" + ceac::tasks::kCalibrationPointsFile);
  const auto fit = ceac::tasks::fit_calibration(points);
  EXPECT_LT(fit.rms_residual_m, 0.0005);
  const Eigen::Vector3d back = fit.apply(screen_to_mocap * Eigen::Vector3d(0.1, -0.05, 0.0));
  EXPECT_NEAR(back.x(), 0.1, 1e-3);
  EXPECT_NEAR(back.y(), -0.05, 1e-3);
}
