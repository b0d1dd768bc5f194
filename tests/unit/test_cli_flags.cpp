// Numeric flags of the laptop tools: NaN, infinities and values out of range are refused while
// parsing (CLI11's ValidationError, exit 105), with a message that names the flag and the value.
// CLI::Range / PositiveNumber / NonNegativeNumber let NaN through and printed a 309-digit bound;
// util::finite_in / finite_positive (util/cli_checks.hpp) replace them.
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <string>

#include "support.hpp"
#include "util/cli_checks.hpp"

namespace ceac {
namespace {

constexpr int kValidation = static_cast<int>(CLI::ExitCodes::ValidationError);

/// Parses `--x VALUE` with `check`; "" if accepted, else the error message.
std::string parse(const CLI::Validator& check, const std::string& value) {
  CLI::App app;
  double x = 0.0;
  app.add_option("--x", x)->check(check);
  try {
    app.parse("--x " + value, false);
  } catch (const CLI::ParseError& e) {
    return e.what();
  }
  return {};
}

TEST(CliChecks, FiniteInRefusesNanInfinitiesAndOutOfRange) {
  const CLI::Validator check = util::finite_in(0.0, 1000.0);
  for (const std::string ok : {"0", "1", "2.5", "1000", "1e3"})
    EXPECT_EQ(parse(check, ok), "") << ok;
  const std::string huge = "1" + std::string(300, '0');  // a 301-digit number
  for (const std::string& bad : std::vector<std::string>{
           "nan", "NaN", "-nan", "inf", "-inf", "infinity", "1e400", "-1", "1000.5", "abc", huge}) {
    const std::string message = parse(check, bad);
    EXPECT_NE(message.find("--x"), std::string::npos) << bad << ": " << message;
    EXPECT_NE(message.find("'" + bad + "'"), std::string::npos) << bad << ": " << message;
    // The bounds as written, not DBL_MAX's 309 digits.
    EXPECT_LT(message.size(), 120u + bad.size()) << message;
  }
}

TEST(CliChecks, FinitePositiveRefusesZero) {
  const CLI::Validator check = util::finite_positive(3600.0);
  EXPECT_EQ(parse(check, "0.001"), "");
  EXPECT_EQ(parse(check, "3600"), "");
  for (const std::string bad : {"0", "-0", "-1", "nan", "inf", "3601"})
    EXPECT_NE(parse(check, bad), "") << bad;
}

TEST(CliChecks, ASeedIsADecimalIntegerBelowTwoToTheSixtyFour) {
  CLI::App app;
  uint64_t seed = 0;
  app.add_option("--seed", seed)->check(util::seed_check());
  for (const std::string ok : {"0", "7", "007", "18446744073709551615"}) {
    EXPECT_NO_THROW(app.parse("--seed " + ok, false)) << ok;
  }
  EXPECT_EQ(seed, 18446744073709551615u);
  for (const std::string bad :
       {"-1", "18446744073709551616", "99999999999999999999", "1e3", "1.5", "+3", "0x10", "abc"})
    EXPECT_THROW(app.parse("--seed " + bad, false), CLI::ValidationError) << bad;
}

// The tools themselves: refused while parsing, before any file or DDS is touched.
TEST(CliFlags, ToolsRefuseNonFiniteAndNegativeValuesByName) {
  test::TempDir dir;
  const std::string ceac = test::bin("ceac");
  const std::string session = ceac + " session --protocol " + dir.file("p.yaml") +
                              " --participant P01 --stature 1.7 --connect-timeout ";
  const struct {
    std::string command, flag, value;
  } cases[] = {
      {ceac + " play " + dir.path().string() + " --speed nan", "--speed", "nan"},
      {ceac + " play " + dir.path().string() + " --speed inf", "--speed", "inf"},
      {ceac + " play " + dir.path().string() + " --speed -1", "--speed", "-1"},
      {ceac + " play " + dir.path().string() + " --speed 1e400", "--speed", "1e400"},
      {ceac + " play " + dir.path().string() + " --wait nan", "--wait", "nan"},
      {session + "-1", "--connect-timeout", "-1"},
      {session + "nan", "--connect-timeout", "nan"},
      {session + "0", "--connect-timeout", "0"},
      {ceac + " session --protocol x --participant P01 --stature nan", "--stature", "nan"},
      {ceac + " calibrate --timeout nan", "--timeout", "nan"},
      {ceac + " whatif " + dir.path().string() + " --zeta nan", "--zeta", "nan"},
      {ceac + " elbow home --device /dev/null --timeout-s nan", "--timeout-s", "nan"},
      {ceac + " elbow home --device /dev/null --duty-percent inf", "--duty-percent", "inf"},
      {ceac + " elbow calibrate --device /dev/null --out x --margin-deg nan", "--margin-deg",
       "nan"},
      {ceac + " elbow calibrate --device /dev/null --out x --flexion-stop-deg 1e400",
       "--flexion-stop-deg", "1e400"},
      {ceac + " replay --input x --output y --gain 1e308", "--gain", "1e308"},
      {ceac + " replay --input x --output y --fc 1e308", "--fc", "1e308"},
      {ceac + " replay --input x --output y --zeta nan", "--zeta", "nan"},
      {test::bin("ceac-mocap") + " --port -5", "--port", "-5"},
      {test::bin("ceac-mocap") + " --port 65536", "--port", "65536"},
      {test::bin("ceac-mocap") + " --speed nan", "--speed", "nan"},
      {test::bin("ceac-mocap") + " --speed inf", "--speed", "inf"},
      {test::bin("ceac-clock") + " --period nan", "--period", "nan"},
      {ceac + " simulate study --output x --seed -1", "--seed", "-1"},
      {ceac + " simulate study --output x --seed 18446744073709551616", "--seed",
       "18446744073709551616"},
      {ceac + " simulate fit --output x --seed 1e3", "--seed", "1e3"},
      {ceac + " simulate line --output x --seed -1", "--seed", "-1"},
      {ceac + " whatif " + dir.path().string() + " --seed -5", "--seed", "-5"},
      {test::bin("ceac-sim") + " --seed -1", "--seed", "-1"},
      {test::bin("ceac-clock") + " --duration -1", "--duration", "-1"},
      {test::bin("ceac-logger") + " --db x.db --duration -1", "--duration", "-1"},
      {test::bin("ceac-logger") + " --db x.db --duration nan", "--duration", "nan"},
      {test::bin("ceac-sim") + " --duration inf", "--duration", "inf"},
      {test::bin("ceac-task") + " --duration 1e400", "--duration", "1e400"},
  };
  for (const auto& c : cases) {
    const auto r = test::run(c.command);
    EXPECT_EQ(r.exit_code, kValidation) << c.command << "\n" << r.output;
    EXPECT_NE(r.output.find(c.flag + ": value '" + c.value + "'"), std::string::npos)
        << c.command << "\n"
        << r.output;
    EXPECT_LT(r.output.size(), 400u) << "a 300-digit bound?\n" << r.output;
  }
}

// A tester (19 Dec): messages that sent the operator the wrong way.
TEST(CliMessages, SayWhatIsWrong) {
  test::TempDir dir;
  test::write_file(dir.file("trunk.csv"), "t,phi_deg\n0,0\n");
  const struct {
    std::string command, says;
  } cases[] = {
      // A file given as the session directory: "no recording at 'trunk.csv/recording.db'".
      {test::bin("ceac") + " export " + dir.file("trunk.csv"),
       "is a file, not a session directory"},
  };
  for (const auto& c : cases) {
    const auto r = test::run(c.command);
    EXPECT_NE(r.exit_code, 0) << c.command;
    EXPECT_NE(r.output.find(c.says), std::string::npos) << c.command << "\n" << r.output;
  }
}

// ceac-sim's config: `seed: -1` ran as seed 18446744073709551615 (its --seed refused it).
TEST(CliFlags, ANegativeSeedInTheSimulationsConfigIsRefused) {
  test::TempDir dir;
  test::write_file(dir.file("sim.yaml"), "seed: -1\n");
  const auto r = test::run(test::bin("ceac-sim") + " --config " + dir.file("sim.yaml") +
                           " --domain 213 --duration 0.1");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("key 'seed': value -1 must be >= 0"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace ceac
