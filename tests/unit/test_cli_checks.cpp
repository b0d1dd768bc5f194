// Floating-point flags refuse nan, inf and out-of-range values (util/cli_checks.hpp): CLI11 2.1's
// Range and PositiveNumber let nan through (every comparison with NaN is false), and the tools'
// `if (x > 0)` then dropped the flag without a word. The check alone, then the real tools.
#include <gtest/gtest.h>

#include <vector>

#include "support.hpp"
#include "util/cli_checks.hpp"

using namespace ceac::test;

namespace {

// Parses `--x VALUE` through `check`; CLI11's exit code (0 = accepted) and its message.
std::pair<int, std::string> parse(const CLI::Validator& check, const std::string& value) {
  CLI::App app;
  double x = -1.0;
  app.add_option("--x", x)->check(check);
  // --x=VALUE: "-inf" alone would be read as short flags
  std::vector<std::string> args{"--x=" + value};
  try {
    app.parse(args);
  } catch (const CLI::ParseError& e) {
    return {e.get_exit_code(), e.what()};
  }
  return {0, ""};
}

}  // namespace

TEST(CliChecks, FiniteInRefusesNanInfAndOutOfRange) {
  const auto check = ceac::util::finite_in(0.001, 5.0);
  for (const char* bad : {"nan", "NaN", "-nan", "inf", "-inf", "infinity", "0", "5.5", "abc"}) {
    const auto [code, message] = parse(check, bad);
    EXPECT_EQ(code, static_cast<int>(CLI::ExitCodes::ValidationError)) << bad;
    EXPECT_NE(message.find("--x"), std::string::npos) << message;  // names the flag
    EXPECT_NE(message.find(bad), std::string::npos) << message;    // and the value
  }
  for (const char* good : {"0.001", "0.25", "5"}) EXPECT_EQ(parse(check, good).first, 0) << good;
}

TEST(CliChecks, PositiveNonNegativeAndNumber) {
  EXPECT_NE(parse(ceac::util::finite_positive(), "nan").first, 0);
  EXPECT_NE(parse(ceac::util::finite_positive(), "inf").first, 0);
  EXPECT_NE(parse(ceac::util::finite_positive(), "0").first, 0);
  EXPECT_NE(parse(ceac::util::finite_positive(), "-1").first, 0);
  EXPECT_EQ(parse(ceac::util::finite_positive(), "1e-9").first, 0);
  EXPECT_EQ(parse(ceac::util::finite_non_negative(), "0").first, 0);
  EXPECT_NE(parse(ceac::util::finite_non_negative(), "-0.1").first, 0);
  EXPECT_NE(parse(ceac::util::finite_non_negative(), "nan").first, 0);
  EXPECT_EQ(parse(ceac::util::finite_number(), "-1").first, 0);
  EXPECT_NE(parse(ceac::util::finite_number(), "nan").first, 0);
  EXPECT_NE(parse(ceac::util::finite_number(), "-inf").first, 0);
}

// The real tools: each must exit with CLI11's validation error (105) naming the flag, before it
// starts anything. `timeout` bounds an old build that ran on with the flag dropped (exit 124).
// DDS domain 229 (nobody on it); nothing here should reach DDS.
TEST(CliChecks, ToolsRefuseNonFiniteFlags) {
  TempDir dir;
  const std::string launch_file = std::string(CEAC_SOURCE_DIR) + "/deploy/sim.yaml";
  struct Case {
    std::string command, flag;
  };
  const std::vector<Case> cases{
      {bin("ceac-controller") + " --sim --stop-motor --deadline nan", "--deadline"},
      {bin("ceac-controller") + " --sim --stop-motor --deadline inf", "--deadline"},
      {bin("ceac-tracker") + " --sim --domain 229 --max-age nan", "--max-age"},
      {bin("ceac-tracker") + " --sim --domain 229 --max-age -1", "--max-age"},
      {bin("ceac-tracker") + " --sim --domain 229 --speed nan", "--speed"},
      {bin("ceac") + " monitor --domain 229 --duration 0.3 --refresh nan", "--refresh"},
      {bin("ceac") + " monitor --domain 229 --duration 0.3 --missing-after nan", "--missing-after"},
      {bin("ceac") + " monitor --domain 229 --duration 0.3 --clock-warn-ms nan", "--clock-warn-ms"},
      {bin("ceac") + " monitor --domain 229 --duration 0.3 --probe-period inf", "--probe-period"},
      {bin("ceac") + " monitor --domain 229 --duration nan", "--duration"},
      {bin("ceac") + " monitor --domain 229 --duration -1", "--duration"},
      {bin("ceac") + " calibrate --domain 229 --timeout nan", "--timeout"},
      {bin("ceac") + " launch --dry-run --duration nan " + launch_file, "--duration"},
  };
  for (const auto& c : cases) {
    const auto result = run("cd " + dir.path().string() + " && timeout 5 " + c.command);
    EXPECT_EQ(result.exit_code, 105) << c.command << "\n" << result.output;
    EXPECT_NE(result.output.find(c.flag), std::string::npos) << c.command << "\n" << result.output;
  }
}
