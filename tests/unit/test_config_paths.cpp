// A configuration error names the file and the key: a directory given as --config (any
// service), and the tracker's axes (axes.up zero, forward parallel to up). The real executables;
// each refuses at start-up (exit 1) before DDS or hardware is touched.
#include <gtest/gtest.h>

#include <string>

#include "support.hpp"

namespace ceac {
namespace {

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(ConfigPaths, ADirectoryAsConfigIsNamed) {
  test::TempDir dir;
  const std::string d = dir.file("configs");
  test::run("mkdir " + d);
  const std::string domain = " --domain 227";
  for (const std::string& command : {
           test::bin("ceac-mocap") + " --config " + d + domain,
           test::bin("ceac-tracker") + " --sim --config " + d + domain,
           test::bin("ceac-controller") + " --sim --config " + d + domain,
           test::bin("ceac") + " elbow home --config " + d + " --device /dev/null",
       }) {
    const auto r = test::run(command);
    EXPECT_NE(r.exit_code, 0) << command << "\n" << r.output;
    EXPECT_TRUE(has(r.output, d + ": is a directory")) << command << "\n" << r.output;
  }
}

TEST(ConfigPaths, TrackerAxesErrorsNameTheFileAndTheKey) {
  test::TempDir dir;
  const struct {
    std::string yaml, key;
  } cases[] = {
      {"axes:\n  up: [0, 0, 0]\n", "axes.up"},
      {"axes:\n  up: [0, 0, .nan]\n", "axes.up"},
      {"axes:\n  up: [0, 0, 1]\n  forward: [0, 0, 2]\n", "axes.forward"},
      {"axes:\n  forward: auto\n  tracker_forward: [0, 0, 0]\n", "axes.tracker_forward"},
  };
  int i = 0;
  for (const auto& c : cases) {
    const std::string file = dir.file("tracker" + std::to_string(i++) + ".yaml");
    test::write_file(file, c.yaml);
    const auto r = test::run(test::bin("ceac-tracker") + " --sim --domain 227 --config " + file);
    EXPECT_EQ(r.exit_code, 1) << c.yaml << r.output;
    EXPECT_TRUE(has(r.output, file + ": key '" + c.key + "'")) << c.yaml << r.output;
  }
}

}  // namespace
}  // namespace ceac
