// The PWM/H-bridge backend against a temporary sysfs tree laid out like the kernel's.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <thread>

#include "pwm/direction_pin.hpp"
#include "pwm/pwm_elbow.hpp"
#include "pwm/sysfs_io.hpp"
#include "status_testing.hpp"
#include "support.hpp"
#include "util/config.hpp"

using ceac::test::IsOk;

using ceac::hw::ElbowReading;
using ceac::hw::PwmElbow;
using ceac::hw::PwmElbowConfig;
using ceac::test::read_file;
using ceac::test::TempDir;
using ceac::test::write_file;
namespace fs = std::filesystem;

namespace {

/// Plays the kernel for a sysfs class directory: when a number is written to `export`, creates
/// the node directory with its attribute files (as the PWM/GPIO drivers do, asynchronously).
class FakeExporter {
 public:
  FakeExporter(fs::path dir, std::string prefix, std::vector<std::string> attrs)
      : dir_(std::move(dir)), prefix_(std::move(prefix)), attrs_(std::move(attrs)) {
    write_file((dir_ / "export").string(), "");
    thread_ = std::thread([this] {
      while (!stop_) {
        const std::string n = read_file((dir_ / "export").string());
        if (!n.empty()) {
          {
            std::lock_guard<std::mutex> lock(m_);
            exported_ = n;
          }
          // The node appears with its attributes in one step (a rename), as the driver's does:
          // a node seen before its files were written had its period overwritten by "0".
          const fs::path node = dir_ / (prefix_ + n), staging = dir_ / ("." + prefix_ + n);
          fs::create_directories(staging);
          for (const auto& a : attrs_) write_file((staging / a).string(), "0\n");
          fs::rename(staging, node);
          ++exports_;
          write_file((dir_ / "export").string(), "");
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(1));  // the fake driver's poll
      }
    });
  }
  ~FakeExporter() {
    stop_ = true;
    thread_.join();
  }
  int exports() const { return exports_; }
  std::string exported() const {
    std::lock_guard<std::mutex> lock(m_);
    return exported_;
  }

 private:
  fs::path dir_;
  std::string prefix_;
  std::vector<std::string> attrs_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<int> exports_{0};
  mutable std::mutex m_;
  std::string exported_;
};

/// A direction pin that records each level with the PWM duty at the moment it was set.
struct PinLog {
  std::vector<std::pair<bool, std::string>> sets;  // (level, duty_cycle file content)
  bool open = false;
  bool released = false;
};

class RecordingPin : public ceac::hw::pwm::DirectionPin {
 public:
  RecordingPin(PinLog& log, std::string duty_file) : log_(log), duty_file_(std::move(duty_file)) {}
  ceac::util::Status open() override {
    log_.open = true;
    return {};
  }
  ceac::util::Status set(bool high) override {
    log_.sets.emplace_back(high, read_file(duty_file_));
    return {};
  }
  void release() override { log_.released = true; }
  std::string describe() const override { return "recording pin"; }

 private:
  PinLog& log_;
  std::string duty_file_;
};

struct Rig {
  TempDir tmp;
  fs::path chip = tmp.path() / "pwmchip0";
  std::unique_ptr<FakeExporter> kernel;
  PinLog pin;

  Rig() {
    fs::create_directories(chip);
    write_file((chip / "npwm").string(), "2\n");
    kernel = std::make_unique<FakeExporter>(
        chip, "pwm", std::vector<std::string>{"period", "duty_cycle", "enable", "polarity"});
  }
  PwmElbowConfig config() const {
    PwmElbowConfig c;
    c.pwm_root = tmp.path().string();
    c.pwm_chip = 0;
    c.pwm_channel = 1;
    c.period_ns = 40'000;
    c.max_velocity_deg_s = 50.0;
    c.export_timeout_ms = 500;
    return c;
  }
  std::unique_ptr<PwmElbow> elbow(const PwmElbowConfig& c) {
    return std::make_unique<PwmElbow>(
        c, std::make_unique<RecordingPin>(pin, (chip / "pwm1" / "duty_cycle").string()));
  }
  std::string attr(const std::string& name) const {
    return *ceac::hw::pwm::read_attr((chip / "pwm1" / name).string());
  }
};

}  // namespace

TEST(Pwm, ConfigureExportsAndSetsThePeriod) {
  Rig rig;
  auto elbow = rig.elbow(rig.config());
  ASSERT_TRUE(IsOk(elbow->configure()));
  EXPECT_EQ(rig.kernel->exports(), 1);
  EXPECT_EQ(rig.kernel->exported(), "1");  // channel 1 written to export
  EXPECT_EQ(rig.attr("period"), "40000");
  EXPECT_EQ(rig.attr("duty_cycle"), "0");
  EXPECT_EQ(rig.attr("enable"), "0");  // configured, not yet enabled
  EXPECT_TRUE(rig.pin.open);
  ASSERT_TRUE(IsOk(elbow->activate()));
  EXPECT_EQ(rig.attr("enable"), "1");
  EXPECT_EQ(rig.attr("duty_cycle"), "0");
  // A second configure on an already-exported channel does not export again.
  auto again = rig.elbow(rig.config());
  ASSERT_TRUE(IsOk(again->configure()));
  EXPECT_EQ(rig.kernel->exports(), 1);
}

TEST(Pwm, DutyIsProportionalAndClamped) {
  Rig rig;
  auto elbow = rig.elbow(rig.config());
  ASSERT_TRUE(IsOk(elbow->configure()));
  ASSERT_TRUE(IsOk(elbow->activate()));
  ASSERT_TRUE(elbow->write(25.0));
  EXPECT_EQ(rig.attr("duty_cycle"), "20000");  // half of 40 us
  ASSERT_TRUE(elbow->write(-10.0));
  EXPECT_EQ(rig.attr("duty_cycle"), "8000");
  ASSERT_TRUE(elbow->write(500.0));
  EXPECT_EQ(rig.attr("duty_cycle"), "40000");  // clamped to the period
  ASSERT_TRUE(elbow->write(-1e9));
  EXPECT_EQ(rig.attr("duty_cycle"), "40000");
  ASSERT_TRUE(elbow->write(std::nan("")));
  EXPECT_EQ(rig.attr("duty_cycle"), "0");
  ASSERT_TRUE(elbow->write(0.0));
  EXPECT_EQ(rig.attr("duty_cycle"), "0");
}

TEST(Pwm, DirectionFollowsTheSignWithTheBridgeOffWhileReversing) {
  Rig rig;
  auto elbow = rig.elbow(rig.config());
  ASSERT_TRUE(IsOk(elbow->configure()));
  ASSERT_TRUE(IsOk(elbow->activate()));
  ASSERT_TRUE(elbow->write(+10.0));  // extend -> extend_level 1
  ASSERT_TRUE(elbow->write(+20.0));  // same direction: pin untouched
  ASSERT_TRUE(elbow->write(-10.0));  // flex -> 0
  ASSERT_TRUE(elbow->write(0.0));    // stop: direction kept
  ASSERT_TRUE(elbow->write(+5.0));
  ASSERT_EQ(rig.pin.sets.size(), 3u);
  EXPECT_TRUE(rig.pin.sets[0].first);
  EXPECT_FALSE(rig.pin.sets[1].first);
  EXPECT_TRUE(rig.pin.sets[2].first);
  for (const auto& s : rig.pin.sets) EXPECT_EQ(s.second, "0");  // duty 0 at each reversal
  // Inverted wiring.
  Rig rig2;
  auto c = rig2.config();
  c.extend_level = 0;
  auto inverted = rig2.elbow(c);
  ASSERT_TRUE(IsOk(inverted->configure()));
  ASSERT_TRUE(IsOk(inverted->activate()));
  ASSERT_TRUE(inverted->write(+10.0));
  ASSERT_EQ(rig2.pin.sets.size(), 1u);
  EXPECT_FALSE(rig2.pin.sets[0].first);
}

TEST(Pwm, DeactivateSetsZeroAndDisables) {
  Rig rig;
  auto elbow = rig.elbow(rig.config());
  ASSERT_TRUE(IsOk(elbow->configure()));
  ASSERT_TRUE(IsOk(elbow->activate()));
  ASSERT_TRUE(elbow->write(30.0));
  ASSERT_NE(rig.attr("duty_cycle"), "0");
  elbow->deactivate();
  EXPECT_EQ(rig.attr("duty_cycle"), "0");
  EXPECT_EQ(rig.attr("enable"), "0");
  EXPECT_FALSE(elbow->write(30.0));  // refused while inactive
  EXPECT_EQ(rig.attr("duty_cycle"), "0");
  elbow->deactivate();  // again: harmless
  EXPECT_EQ(rig.attr("enable"), "0");
}

TEST(Pwm, MissingPwmChipGivesAClearError) {
  TempDir tmp;
  PwmElbowConfig c;
  c.pwm_root = tmp.path().string();
  c.pwm_chip = 3;
  PinLog log;
  PwmElbow elbow(c, std::make_unique<RecordingPin>(log, "/dev/null"));
  auto err = elbow.configure();
  ASSERT_FALSE(err.ok());
  EXPECT_NE(err.message().find(tmp.file("pwmchip3")), std::string::npos) << err.message();
  EXPECT_NE(err.message().find("dtoverlay=pwm"), std::string::npos) << err.message();
  EXPECT_FALSE(elbow.activate().ok());
  EXPECT_FALSE(elbow.write(10.0));
  elbow.deactivate();
}

TEST(Pwm, ChannelBeyondNpwmAndExportTimeoutAreReported) {
  Rig rig;
  auto c = rig.config();
  c.pwm_channel = 2;  // npwm = 2
  auto err = rig.elbow(c)->configure();
  ASSERT_FALSE(err.ok());
  EXPECT_NE(err.message().find("channel 2 does not exist"), std::string::npos) << err.message();
  // A chip whose export never produces the channel (no kernel thread here).
  TempDir tmp;
  fs::create_directories(tmp.path() / "pwmchip0");
  write_file(tmp.file("pwmchip0/export"), "");
  PwmElbowConfig c2;
  c2.pwm_root = tmp.path().string();
  c2.export_timeout_ms = 30;
  PinLog log;
  PwmElbow elbow(c2, std::make_unique<RecordingPin>(log, "/dev/null"));
  err = elbow.configure();
  ASSERT_FALSE(err.ok());
  EXPECT_NE(err.message().find("did not appear within 30 ms"), std::string::npos) << err.message();
}

TEST(Pwm, OpenLoopEstimateIntegratesTheCommand) {
  Rig rig;
  auto c = rig.config();
  c.initial_flexion_deg = 90.0;
  auto elbow = rig.elbow(c);
  ASSERT_TRUE(IsOk(elbow->configure()));
  ASSERT_TRUE(IsOk(elbow->activate()));
  ElbowReading r;
  ASSERT_TRUE(elbow->read(r));
  EXPECT_NEAR(r.flexion_deg, 90.0, 1e-6);
  ASSERT_TRUE(elbow->write(20.0));  // extend at 20 deg/s
  const auto t0 = std::chrono::steady_clock::now();
  // The subject of the test, not a synchronisation: the estimate integrates elapsed time.
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_TRUE(elbow->read(r));
  const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_NEAR(r.flexion_deg, 90.0 - 20.0 * dt, 0.2);
  EXPECT_DOUBLE_EQ(r.extension_velocity_deg_s, 20.0);
  EXPECT_TRUE(elbow->open_loop());
}

TEST(Pwm, SoftRomStopsOnTheEstimate) {
  Rig rig;
  auto c = rig.config();
  c.initial_flexion_deg = 6.0;    // 1 deg from the 5 deg extension limit
  c.limits.braking_time_s = 0.0;  // the stop itself (the braking margin: test_tracker_input)
  auto elbow = rig.elbow(c);
  ASSERT_TRUE(IsOk(elbow->configure()));
  ASSERT_TRUE(IsOk(elbow->activate()));
  ASSERT_TRUE(elbow->write(50.0));
  ElbowReading r;
  // The estimate reaches the limit (1 deg at 50 deg/s: 20 ms) and stops on it.
  EXPECT_TRUE(ceac::test::eventually(
      [&] { return elbow->read(r) && r.flexion_deg == 5.0 && r.extension_velocity_deg_s == 0.0; },
      std::chrono::seconds(2)))
      << r.flexion_deg << " deg at " << r.extension_velocity_deg_s << " deg/s";
  ASSERT_TRUE(elbow->write(50.0));  // further out: refused
  EXPECT_EQ(rig.attr("duty_cycle"), "0");
  ASSERT_TRUE(elbow->write(-25.0));  // back in: allowed
  EXPECT_EQ(rig.attr("duty_cycle"), "20000");
}

TEST(Pwm, PotentiometerFileIsMeasured) {
  Rig rig;
  const std::string adc = rig.tmp.file("in_voltage0_raw");
  write_file(adc, "1234\n");
  auto c = rig.config();
  c.position_file = adc;
  c.adc_counts_per_deg = 10.0;
  c.adc_offset = 34.0;
  auto elbow = rig.elbow(c);
  ASSERT_TRUE(IsOk(elbow->configure()));
  ElbowReading r;
  ASSERT_TRUE(elbow->read(r));
  EXPECT_DOUBLE_EQ(r.flexion_deg, 120.0);
  // Not a synchronisation: the velocity is a difference over time, so time must pass.
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  write_file(adc, "1134\n");  // 110 deg: it extended
  ASSERT_TRUE(elbow->read(r));
  EXPECT_DOUBLE_EQ(r.flexion_deg, 110.0);
  EXPECT_GT(r.extension_velocity_deg_s, 0.0);
  write_file(adc, "garbage");
  auto failed = elbow->read(r);
  EXPECT_FALSE(failed.ok());
  EXPECT_NE(failed.message().find(adc), std::string::npos) << failed.message();
  // std::stod reads these as numbers; a NaN flexion would pass every soft-ROM comparison.
  for (const char* text : {"nan\n", "inf\n", "-inf\n"}) {
    write_file(adc, text);
    failed = elbow->read(r);
    EXPECT_FALSE(failed.ok()) << text;
    EXPECT_NE(failed.message().find(adc), std::string::npos) << failed.message();
  }
}

TEST(Pwm, SysfsDirectionPinExportsAndDrives) {
  TempDir tmp;
  FakeExporter kernel(tmp.path(), "gpio", {"direction", "value"});
  ceac::hw::pwm::SysfsDirectionPin pin(tmp.path().string(), 23, 500);
  ASSERT_TRUE(IsOk(pin.open()));
  EXPECT_EQ(kernel.exported(), "23");
  EXPECT_EQ(read_file(tmp.file("gpio23/direction")), "low");
  EXPECT_EQ(read_file(tmp.file("gpio23/value")), "0");
  ASSERT_TRUE(pin.set(true));
  EXPECT_EQ(read_file(tmp.file("gpio23/value")), "1");
  pin.release();
  EXPECT_EQ(read_file(tmp.file("gpio23/value")), "0");
  EXPECT_FALSE(pin.set(true));  // released
}

TEST(Pwm, SysfsDirectionPinThroughTheBackend) {
  Rig rig;
  const fs::path gpio = rig.tmp.path() / "gpio";
  fs::create_directories(gpio);
  FakeExporter kernel(gpio, "gpio", {"direction", "value"});
  auto c = rig.config();
  c.direction_driver = "sysfs";
  c.gpio_sysfs_root = gpio.string();
  c.gpio_line = 17;
  PwmElbow elbow(c);
  ASSERT_TRUE(IsOk(elbow.configure()));
  ASSERT_TRUE(IsOk(elbow.activate()));
  ASSERT_TRUE(elbow.write(10.0));
  EXPECT_EQ(read_file((gpio / "gpio17/value").string()), "1");
  ASSERT_TRUE(elbow.write(-10.0));
  EXPECT_EQ(read_file((gpio / "gpio17/value").string()), "0");
}

TEST(Pwm, GpiodMissingChipGivesAClearError) {
  ceac::hw::pwm::GpiodDirectionPin pin("gpiochip-ceac-missing", 5);
  auto err = pin.open();
  ASSERT_FALSE(err.ok());
  EXPECT_NE(err.message().find("gpiochip-ceac-missing"), std::string::npos) << err.message();
  EXPECT_FALSE(pin.set(true));
  pin.release();
  ceac::hw::pwm::GpiodDirectionPin by_path("/dev/gpiochip-ceac-missing", 5);
  ASSERT_FALSE(by_path.open().ok());
}

TEST(Pwm, ConfigFromYaml) {
  ceac::util::ConfigReader r(
      YAML::Load("pwm_chip: 0\npwm_channel: 1\nperiod_ns: 25000\ngpio_line: 24\n"
                 "direction_driver: sysfs\nextend_level: 0\nposition_file: /tmp/x\n"),
      "elbow.yaml");
  const auto c = ceac::hw::pwm_config_from(r);
  EXPECT_EQ(c.pwm_channel, 1);
  EXPECT_EQ(c.period_ns, 25000);
  EXPECT_EQ(c.gpio_line, 24u);
  EXPECT_EQ(c.direction_driver, "sysfs");
  EXPECT_EQ(c.extend_level, 0);
  EXPECT_EQ(c.position_file, "/tmp/x");
  const auto bad = [](const std::string& yaml) {
    try {
      ceac::hw::pwm_config_from(ceac::util::ConfigReader(YAML::Load(yaml), "elbow.yaml"));
    } catch (const ceac::util::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(bad("direction_driver: spi").find("'direction_driver'"), std::string::npos);
  EXPECT_NE(bad("extend_level: 2").find("must be 0 or 1"), std::string::npos);
  EXPECT_NE(bad("pwmchip: 0").find("unknown key 'pwmchip'"), std::string::npos);
}

// The watchdog's stop while the control loop is stuck inside a driver call: here the ADC read
// blocks (its file is a FIFO whose writer never writes). emergency_stop() cannot take the
// device lock the read holds; it disables the output through the channel's own file, at once.
TEST(Pwm, EmergencyStopDisablesTheOutputWhileAReadHangs) {
  Rig rig;
  const std::string adc = rig.tmp.file("in_voltage0_raw");
  write_file(adc, "900\n");
  auto c = rig.config();
  c.position_file = adc;
  c.adc_counts_per_deg = 10.0;
  auto elbow = rig.elbow(c);
  ASSERT_TRUE(IsOk(elbow->configure()));
  ASSERT_TRUE(IsOk(elbow->activate()));
  ASSERT_TRUE(elbow->write(-20.0));
  ASSERT_EQ(rig.attr("enable"), "1");
  // The ADC file now blocks: a FIFO.
  fs::remove(adc);
  ASSERT_EQ(mkfifo(adc.c_str(), 0600), 0);
  std::atomic<bool> read_returned{false};
  std::thread loop([&] {
    ceac::hw::ElbowReading r;
    (void)elbow->read(r);  // what it reads is beside the point: it blocks
    read_returned = true;
  });
  // Open the writer end once the reader is there (ENXIO before): the read then blocks inside
  // the driver call, holding the device lock, until the writer closes.
  int writer = -1;
  ASSERT_TRUE(ceac::test::eventually(
      [&] {
        writer = ::open(adc.c_str(), O_WRONLY | O_NONBLOCK);
        return writer >= 0;
      },
      std::chrono::seconds(10)));
  EXPECT_TRUE(elbow->emergency_stop());
  EXPECT_FALSE(read_returned.load());  // the stop did not wait for the hanging read
  EXPECT_EQ(rig.attr("enable"), "0");
  ASSERT_EQ(::write(writer, "900\n", 4), 4);
  ::close(writer);
  loop.join();
  EXPECT_TRUE(read_returned.load());
}
