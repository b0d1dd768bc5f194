// ceac snapshots: the task server's screens rendered headless from scripted pen samples, for a
// person to look at (the images are not committed; docs/tasks.md says how to make them).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <opencv2/imgcodecs.hpp>

#include "commands.hpp"
#include "contracts/contracts.hpp"
#include "tasks/calibration.hpp"
#include "tasks/render.hpp"
#include "tasks/session.hpp"
#include "util/cli_checks.hpp"

namespace ceac::cli {

namespace {
struct SnapshotArgs {
  std::string output;
  std::string paths_dir = std::string(CEAC_SOURCE_DIR) + "/experiment/paths";
  std::string layouts_dir = std::string(CEAC_SOURCE_DIR) + "/experiment/layouts";
  int width_px = 1280;
  int height_px = 720;
  double px_per_m = 1376.0;
};

constexpr int64_t kFrameNs = 16'666'667;  // 60 Hz, the mocap rate

struct Script {
  tasks::TaskSession session;
  int64_t t_ns = 1'000'000'000;
  uint64_t request = 0;

  explicit Script(const tasks::SessionConfig& cfg) : session(cfg) {}
  void command(contracts::TaskAction action, const std::string& task, const std::string& path,
               const std::string& speed, bool feedback = true) {
    tasks::Command c{++request, contracts::to_string(action), "snapshot", task, path, speed,
                     feedback};
    const tasks::Status s = session.handle(c, t_ns);
    if (s.event == contracts::TaskEvent::kRejected) throw std::runtime_error(s.error);
  }
  void pen(const Eigen::Vector3d& p) {
    t_ns += kFrameNs;
    session.update({t_ns, p, true});
  }
  /// Draws along the path from arc a to arc b at 5 cm/s, at height z.
  /// off_normal_m moves the pen sideways, perpendicular to the path.
  void draw(double a_m, double b_m, double z_m, double off_normal_m = 0.0) {
    const double step = 0.05 / 60.0;
    for (double s = a_m; s <= b_m; s += step) {
      const Eigen::Vector2d p = tasks::point_at(*session.path(), s);
      const Eigen::Vector2d tangent =
          (tasks::point_at(*session.path(), s + 0.002) - p).normalized();
      const Eigen::Vector2d xy = p + off_normal_m * Eigen::Vector2d(tangent.y(), -tangent.x());
      pen({xy.x(), xy.y(), z_m});
    }
  }
};
}  // namespace

void add_snapshots_command(CLI::App& app, Run& run) {
  auto args = std::make_shared<SnapshotArgs>();
  CLI::App* cmd = app.add_subcommand(
      "snapshots",
      "Render the task server's screens (paths with the zone, feedback, trace with a "
      "pen lift, reaching countdown) to PNG files");
  cmd->add_option("--output", args->output, "Folder for the PNG files")->required();
  cmd->add_option("--paths", args->paths_dir, "Folder of path files")->capture_default_str();
  cmd->add_option("--layouts", args->layouts_dir, "Folder of reaching layouts")
      ->capture_default_str();
  // The bounds of ceac-task's display.*: a width of 0 was reported as "cannot write <file>",
  // a scale <= 0 drew blank images with exit 0, 100000 px asked OpenCV for 30 GB.
  cmd->add_option("--width", args->width_px, "Image width (px)")
      ->capture_default_str()
      ->check(CLI::Range(64, 16384));
  cmd->add_option("--height", args->height_px, "Image height (px)")
      ->capture_default_str()
      ->check(CLI::Range(64, 16384));
  cmd->add_option("--px-per-m", args->px_per_m, "Scale (px per m)")
      ->capture_default_str()
      ->check(util::finite_positive(1e6));
  cmd->callback([args, &run] {
    run = [args]() -> int {
      tasks::SessionConfig cfg;
      cfg.paths_dir = args->paths_dir;
      cfg.layouts_dir = args->layouts_dir;
      tasks::DisplayConfig display;
      display.width_px = args->width_px;
      display.height_px = args->height_px;
      display.px_per_m = args->px_per_m;
      tasks::Renderer renderer(display);
      std::error_code ec;
      std::filesystem::create_directories(args->output, ec);
      int written = 0;
      auto write = [&](const cv::Mat& image, const std::string& name) {
        const std::string file = args->output + "/" + name + ".png";
        bool ok = false;
        try {
          ok = cv::imwrite(file, image);
        } catch (const cv::Exception&) {
        }
        if (!ok) throw std::runtime_error("cannot write " + file);
        std::printf("%s\n", file.c_str());
        ++written;
      };
      auto save = [&](const Script& s, const std::string& name) {
        write(renderer.render(s.session), name);
      };

      for (const char* size : {"large", "small"}) {
        Script s(cfg);
        s.command(contracts::TaskAction::kLoad, "drawing", std::string("experimental_") + size,
                  "MEDIUM");
        save(s, std::string("experimental_") + size + "_zone");
      }
      {
        // Green: pen down on the path, a third of the way round.
        Script s(cfg);
        s.command(contracts::TaskAction::kLoad, "drawing", "experimental_large", "SLOW");
        s.command(contracts::TaskAction::kStart, "", "", "");
        s.draw(0.0, 0.35, 0.0);
        save(s, "feedback_in_zone_green");
        // White: the pen drifts 2.5 cm off the path (outside the 1 cm zone).
        s.draw(0.35, 0.45, 0.0, 0.025);
        save(s, "feedback_out_of_zone_white");
      }
      {
        // Pen lift: 10 cm drawn with the pen 1 cm above the surface leave no trace.
        Script s(cfg);
        s.command(contracts::TaskAction::kLoad, "drawing", "experimental_large", "FAST",
                  /*feedback=*/false);
        s.command(contracts::TaskAction::kStart, "", "", "");
        s.draw(0.0, 0.30, 0.0);
        s.draw(0.30, 0.40, 0.010);
        s.draw(0.40, 0.70, 0.0);
        save(s, "trace_with_pen_lift");
      }
      {
        // Reaching: two targets acquired, the pen 4 mm from the top of target 3, countdown running.
        Script s(cfg);
        s.command(contracts::TaskAction::kLoad, "reaching", "reaching_main", "");
        s.command(contracts::TaskAction::kStart, "", "", "");
        const auto& targets = s.session.layout()->targets;
        for (int k = 0; k < 2; ++k)
          for (int i = 0; i < 125; ++i) s.pen(targets[k].centre_m());
        for (int i = 0; i < 48; ++i) s.pen(targets[2].centre_m() + Eigen::Vector3d(0.004, 0, 0));
        save(s, "reaching_countdown");
        // The pen right over the cued target's centre, 3 cm above its top (outside the sphere):
        // the number, the depth and the pen's height stay readable beside it.
        s.pen(targets[2].centre_m() + Eigen::Vector3d(0, 0, 0.03));
        save(s, "reaching_pen_over_target");
      }
      {
        // The paper's 20 cm line with A / B / B', drawn out to B.
        Script s(cfg);
        s.command(contracts::TaskAction::kLoad, "drawing", "line_20cm", "SLOW");
        s.command(contracts::TaskAction::kStart, "", "", "");
        s.draw(0.0, 0.2, 0.0);
        save(s, "line_20cm");
      }
      {
        // Calibration: rulers, a 100 mm square, the known points; the third is being touched.
        tasks::CalibrationView view;
        view.targets_m = tasks::default_calibration_targets();
        view.active = 2;
        view.hold_progress = 0.6;
        view.instruction = "Touch P3 with the pen tip and hold still";
        view.pen_m = view.targets_m[2] + Eigen::Vector2d(0.001, -0.001);
        write(renderer.render_calibration(view), "calibration");
      }
      std::fprintf(stderr, "ceac snapshots: %d images in %s\n", written, args->output.c_str());
      return 0;
    };
  });
}

}  // namespace ceac::cli
