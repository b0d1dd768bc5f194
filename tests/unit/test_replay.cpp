// `ceac replay` against its contract, through the real executable.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "replay/replay.hpp"
#include "support.hpp"
#include "util/csv.hpp"

using ceac::test::bin;
using ceac::test::run;
using ceac::test::TempDir;
using ceac::test::write_file;

namespace {
std::string step_csv() {
  std::ostringstream s;
  s << "t,phi_deg\n";
  for (int i = 0; i <= 3000; ++i) s << i * 0.01 << "," << (i >= 100 ? 10.0 : 0.0) << "\n";
  return s.str();
}
}  // namespace

TEST(ReplayCli, WritesTheContractColumnsOneRowPerInputRow) {
  TempDir dir;
  write_file(dir.file("in.csv"), step_csv());
  auto r = run(bin("ceac") + " replay --zeta 0 --input " + dir.file("in.csv") + " --output " +
               dir.file("out.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto out = ceac::util::read_csv(dir.file("out.csv"));
  for (const char* col : {"t", "phi_deg", "phi_ref_deg", "error_deg", "omega_deg_s", "theta_deg"})
    EXPECT_TRUE(out.find(col)) << col;
  ASSERT_EQ(out.rows.size(), 3001u);
  // Step of 10 deg, zeta = 0: final theta = lambda tau dphi = 3 * 1.5915 * 10.
  const double theta = out.number(3000, *out.find("theta_deg"));
  EXPECT_NEAR(theta, 3.0 / (2 * M_PI * 0.1) * 10.0, 0.01 * 47.75);
  EXPECT_DOUBLE_EQ(out.number(0, *out.find("theta_deg")), 0.0);
}

TEST(ReplayCli, CccAndParametersChangeTheResult) {
  TempDir dir;
  write_file(dir.file("in.csv"), step_csv());
  auto r = run(bin("ceac") + " replay --controller ccc --zeta 1 --gain 2 --input " +
               dir.file("in.csv") + " --output " + dir.file("out.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto out = ceac::util::read_csv(dir.file("out.csv"));
  // CCC: fixed reference -> omega = 2 * (10 - 1) for the whole step.
  EXPECT_DOUBLE_EQ(out.number(2000, *out.find("omega_deg_s")), 18.0);
  EXPECT_DOUBLE_EQ(out.number(2000, *out.find("phi_ref_deg")), 0.0);
}

TEST(ReplayCli, PoseInputIsConvertedToTrunkFlexion) {
  TempDir dir;
  std::ostringstream s;
  s.precision(15);
  s << "t,x,y,z,qw,qx,qy,qz\n";
  // Flexion about the mediolateral axis (-x in OpenVR), from 0 to 20 deg.
  for (int i = 0; i <= 200; ++i) {
    const double f = (i < 100 ? 0.0 : 20.0) * M_PI / 180.0;
    s << i * 0.01 << ",0,1.4,0," << std::cos(f / 2) << "," << -std::sin(f / 2) << ",0,0\n";
  }
  write_file(dir.file("poses.csv"), s.str());
  auto r = run(bin("ceac") + " replay --input " + dir.file("poses.csv") + " --output " +
               dir.file("out.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto out = ceac::util::read_csv(dir.file("out.csv"));
  EXPECT_NEAR(out.number(150, *out.find("phi_deg")), 20.0, 1e-6);
  EXPECT_GT(out.number(150, *out.find("omega_deg_s")), 0.0);
}

TEST(ReplayCli, MalformedInputNamesFileLineAndColumn) {
  TempDir dir;
  write_file(dir.file("bad.csv"), "t,phi_deg\n0,0\n0.01,oops\n");
  auto r = run(bin("ceac") + " replay --input " + dir.file("bad.csv") + " --output " +
               dir.file("o.csv"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("bad.csv:3:2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("phi_deg"), std::string::npos) << r.output;

  write_file(dir.file("back.csv"), "t,phi_deg\n0,0\n0.02,1\n0.01,1\n");
  r = run(bin("ceac") + " replay --input " + dir.file("back.csv") + " --output " +
          dir.file("o.csv"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("back.csv:4:1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("backwards"), std::string::npos) << r.output;

  write_file(dir.file("cols.csv"), "time,angle\n0,0\n");
  r = run(bin("ceac") + " replay --input " + dir.file("cols.csv") + " --output " +
          dir.file("o.csv"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("missing column 't'"), std::string::npos) << r.output;

  write_file(dir.file("q.csv"), "t,qw,qx,qy,qz\n0,1,0,0,0\n0.01,0,0,0,0\n");
  r = run(bin("ceac") + " replay --input " + dir.file("q.csv") + " --output " + dir.file("o.csv"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("q.csv:3:2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("degenerate quaternion"), std::string::npos) << r.output;

  // No trunk bends 1e308 deg: refused as the controller refuses it (the law alone gave inf).
  write_file(dir.file("huge.csv"), "t,phi_deg\n0,1\n0.01,1e308\n0.02,3\n");
  r = run(bin("ceac") + " replay --input " + dir.file("huge.csv") + " --output " +
          dir.file("o.csv"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("huge.csv:3:2: column 'phi_deg': '1e308' is not a trunk angle"),
            std::string::npos)
      << r.output;

  r = run(bin("ceac") + " replay --input " + dir.file("missing.csv") + " --output " +
          dir.file("o.csv"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("missing.csv"), std::string::npos) << r.output;
}

// --output naming the input replaced the recorded trunk with the law's table (exit 0).
TEST(ReplayCli, OutputNeverOverwritesTheInput) {
  TempDir dir;
  write_file(dir.file("trunk.csv"), step_csv());
  for (const std::string& out : {dir.file("trunk.csv"), dir.path().string() + "/./trunk.csv"}) {
    auto r = run(bin("ceac") + " replay --input " + dir.file("trunk.csv") + " --output " + out);
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("is the input"), std::string::npos) << r.output;
    EXPECT_EQ(ceac::test::read_file(dir.file("trunk.csv")), step_csv());
  }
}

TEST(ReplayCli, InvalidParametersAreRefusedByName) {
  TempDir dir;
  write_file(dir.file("in.csv"), step_csv());
  // Refused while parsing, by the flag and its range (exit 105), before any file is touched.
  for (auto [flag, name] :
       {std::pair{"--zeta -1", "--zeta: value '-1'"}, std::pair{"--fc 0", "--fc: value '0'"},
        std::pair{"--gain -2", "--gain: value '-2'"}, std::pair{"--fc nan", "--fc: value 'nan'"}}) {
    auto r = run(bin("ceac") + " replay " + flag + " --input " + dir.file("in.csv") + " --output " +
                 dir.file("o.csv"));
    EXPECT_EQ(r.exit_code, 105) << flag;
    EXPECT_NE(r.output.find(name), std::string::npos) << flag << ": " << r.output;
  }
  auto r = run(bin("ceac") + " replay --controller pid --input " + dir.file("in.csv") +
               " --output " + dir.file("o.csv"));
  EXPECT_NE(r.exit_code, 0);
  r = run(bin("ceac") + " replay --up 0,1 --input " + dir.file("in.csv") + " --output " +
          dir.file("o.csv"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--up"), std::string::npos) << r.output;
}
