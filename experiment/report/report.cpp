#include "report/report.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "analysis/stats.hpp"
#include "report/plot_stream.hpp"
#include "report/workload.hpp"
#include "util/csv.hpp"

namespace ceac::report {

namespace fs = std::filesystem;

std::vector<TrialEntry> read_session(const std::string& dir) {
  if (!fs::exists(fs::path(dir) / "session.json"))
    throw std::runtime_error(dir + ": not an exported session (no session.json)");
  const auto table = util::read_csv((fs::path(dir) / "trials.csv").string());
  const char* cols[] = {"trial_id", "participant", "arm", "task", "size", "speed", "repetition"};
  size_t idx[7];
  for (int i = 0; i < 7; ++i) idx[i] = table.require(cols[i]);
  const auto path_col = table.find("path");
  const auto layout_col = table.find("layout"), mode_col = table.find("controller_mode");
  std::vector<TrialEntry> out;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    const auto& row = table.rows[r];
    TrialEntry e;
    e.session_dir = dir;
    e.trial_id = row[idx[0]];
    e.participant = row[idx[1]];
    e.arm = row[idx[2]];
    e.task = row[idx[3]];
    e.size = row[idx[4]];
    e.speed = row[idx[5]];
    e.repetition = row[idx[6]];
    if (e.task != "drawing" && e.task != "reaching")
      throw util::CsvError(table.where(r, idx[3]) + ": column 'task': '" + e.task +
                           "' is neither drawing nor reaching");
    if (path_col && !row[*path_col].empty())
      e.path_file = (fs::path(dir) / row[*path_col]).string();
    if (e.task == "drawing" && e.path_file.empty())
      throw util::CsvError(table.where(r, path_col ? *path_col : 0) +
                           ": a drawing trial needs its path file");
    e.trial_file = (fs::path(dir) / "trials" / (e.trial_id + ".csv")).string();
    if (layout_col) e.layout = row[*layout_col];
    if (mode_col) e.controller_mode = row[*mode_col];
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<std::string> parse_formats(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream list(text);
  for (std::string f; std::getline(list, f, ',');) {
    if (f != "png" && f != "svg" && f != "pdf")
      throw std::invalid_argument("--format: '" + f + "' is not one of png, svg, pdf");
    out.push_back(f);
  }
  if (out.empty()) throw std::invalid_argument("--format: no format given");
  return out;
}

const std::vector<std::string>& metric_columns() {
  static const std::vector<std::string> cols = {"completion_time_s",
                                                "precision_mm",
                                                "sparc",
                                                "sparc_paper",
                                                "path_length_ratio",
                                                "sjvi",
                                                "rom_trunk_deg",
                                                "rom_shoulder_deg",
                                                "rom_elbow_deg",
                                                "total_movement_trunk_deg",
                                                "total_movement_shoulder_deg",
                                                "total_movement_elbow_deg"};
  return cols;
}

std::string metric_label(const std::string& metric) {
  static const std::map<std::string, std::string> labels = {
      {"completion_time_s", "completion time (s)"},
      {"precision_mm", "precision (mm)"},
      {"sparc", "smoothness, SPARC (-)"},
      {"sparc_paper", "smoothness, SPARC as in the paper (-)"},
      {"path_length_ratio", "path length ratio (-)"},
      {"sjvi", "shoulder-elbow joint velocity index (-)"},
      {"rom_trunk_deg", "trunk range of motion (deg)"},
      {"rom_shoulder_deg", "shoulder range of motion (deg)"},
      {"rom_elbow_deg", "elbow range of motion (deg)"},
      {"total_movement_trunk_deg", "total trunk movement (deg)"},
      {"total_movement_shoulder_deg", "total shoulder movement (deg)"},
      {"total_movement_elbow_deg", "total elbow movement (deg)"}};
  const auto it = labels.find(metric);
  return it == labels.end() ? metric : it->second;
}

namespace {
std::vector<double> metric_values(const analysis::Metrics& m) {
  return {m.completion_time_s,
          m.precision_mm,
          m.sparc,
          m.sparc_paper,
          m.path_length_ratio,
          m.sjvi,
          m.rom_deg.trunk,
          m.rom_deg.shoulder,
          m.rom_deg.elbow,
          m.total_movement_deg.trunk,
          m.total_movement_deg.shoulder,
          m.total_movement_deg.elbow};
}

/// Elbow-active samples: the recording's `elbow_active` column if it has one (the controller's
/// eps* > 0 flag), otherwise |elbow velocity| >= 1 deg/s.
std::vector<bool> elbow_active(const analysis::Trial& t) {
  std::vector<bool> active(t.size(), false);
  for (size_t c = 0; c < t.extra_names.size(); ++c)
    if (t.extra_names[c] == "elbow_active") {
      for (size_t i = 0; i < t.size(); ++i) {
        const auto v = util::parse_double(t.extra_cells[i][c]);
        active[i] = v && *v != 0.0;
      }
      return active;
    }
  const auto v = analysis::derivative(t.t_s, t.elbow_deg);
  for (size_t i = 0; i < t.size(); ++i) active[i] = std::fabs(v[i]) >= 1.0;
  return active;
}

// ----- The paper's Fig. 3 and Fig. 8 from recorded trials -----

/// A drawing trial on a line path (experiment/paths/line_20cm.csv and the like).
bool is_line_trial(const TrialEntry& e) {
  return e.task == "drawing" && fs::path(e.path_file).stem().string().rfind("line", 0) == 0;
}

/// A, B, B' from the path file's `mark` column; else its start and its farthest point.
LineMarks line_marks(const std::string& path_file) {
  LineMarks m{NAN, NAN, NAN};
  const auto table = util::read_csv(path_file);
  const size_t y = table.require("y");
  const auto mark = table.find("mark");
  for (size_t r = 0; mark && r < table.rows.size(); ++r) {
    const std::string& name = table.rows[r][*mark];
    if (name == "A") m.a_m = table.number(r, y);
    if (name == "B") m.b_m = table.number(r, y);
    if (name == "B'") m.b_prime_m = table.number(r, y);
  }
  if (!std::isfinite(m.a_m) && !table.rows.empty()) m.a_m = table.number(0, y);
  if (!std::isfinite(m.b_m))
    for (size_t r = 0; r < table.rows.size(); ++r)
      if (!std::isfinite(m.b_m) || table.number(r, y) > m.b_m) m.b_m = table.number(r, y);
  return m;
}

/// The arm of a trial in the paper's words, and its column order in Fig. 3 (CCC, CEAC, natural).
std::pair<std::string, int> line_arm(const TrialEntry& e) {
  if (e.arm == "natural") return {"natural arm", 3};
  std::string mode = e.controller_mode;
  for (char& c : mode) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (mode == "CCC") return {"CCC", 0};
  if (mode == "CEAC") return {"CEAC", 1};
  return {mode.empty() ? e.arm : e.arm + " (" + mode + ")", 2};
}

/// The layout of a reaching trial, in the session (`layouts/<file>` as the export copies it, or
/// the name alone); "" if the session does not hold it.
std::string layout_file(const TrialEntry& e) {
  if (e.layout.empty()) return "";
  const fs::path dir(e.session_dir), name(e.layout);
  for (const fs::path& f : {dir / name, dir / "layouts" / name,
                            dir / "layouts" / (e.layout + ".csv"), dir / (e.layout + ".csv")})
    if (fs::is_regular_file(f)) return f.string();
  return "";
}

/// The targets where the session holds no layout: the pen where each target's cue ended (the
/// task server moves on once the pen has held the target's 1 cm sphere).
std::vector<ReachTarget> targets_from_trial(const analysis::Trial& t) {
  std::map<int, ReachTarget> last;
  for (size_t i = 0; i < t.size(); ++i)
    if (t.target[i] > 0) last[t.target[i]] = {t.target[i], t.x_m[i], t.y_m[i], t.z_m[i]};
  std::vector<ReachTarget> out;
  out.reserve(last.size());
  for (const auto& [id, target] : last) out.push_back(target);
  return out;
}

const char* const kDrawingStats[] = {"completion_time_s",
                                     "precision_mm",
                                     "sparc",
                                     "rom_trunk_deg",
                                     "rom_shoulder_deg",
                                     "rom_elbow_deg",
                                     "total_movement_trunk_deg",
                                     "total_movement_shoulder_deg",
                                     "total_movement_elbow_deg"};
const char* const kReachingStats[] = {"completion_time_s",
                                      "path_length_ratio",
                                      "sparc",
                                      "sparc_paper",
                                      "sjvi",
                                      "rom_trunk_deg",
                                      "rom_shoulder_deg",
                                      "rom_elbow_deg",
                                      "total_movement_trunk_deg",
                                      "total_movement_shoulder_deg",
                                      "total_movement_elbow_deg"};
// The figures a report wrote are listed in figures/.ceac-report: the next report into the same
// directory removes them first, so that a figure the new sessions do not make (a reaching task
// the first report had) is not left beside the new ones as if it were theirs. Files the report
// did not write are never touched.
constexpr const char* kFigureList = ".ceac-report";

fs::file_time_type remove_previous_figures(const fs::path& figures_dir) {
  std::ifstream list(figures_dir / kFigureList);
  std::string name;
  while (std::getline(list, name)) {
    if (name.empty() || name.find('/') != std::string::npos || name == "." || name == "..")
      continue;  // only plain names inside figures/
    std::error_code ec;
    fs::remove(figures_dir / name, ec);
  }
  return fs::file_time_type::clock::now();
}

void list_figures(const fs::path& figures_dir, fs::file_time_type run_started) {
  std::ofstream list(figures_dir / kFigureList);
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(figures_dir, ec)) {
    const std::string name = entry.path().filename().string();
    std::error_code time_ec;
    if (name != kFigureList && entry.is_regular_file(time_ec) &&
        fs::last_write_time(entry.path(), time_ec) >= run_started && !time_ec)
      list << name << "\n";
  }
}
}  // namespace

size_t make_report(const std::vector<std::string>& dirs, const ReportOptions& opt,
                   const Progress& progress) {
  std::vector<TrialEntry> trials;
  // A session given twice (a glob and a name, a backup copy beside the original) doubled every
  // trial in the statistics without a word.
  std::map<std::string, std::string> session_ids;  // id -> the directory that had it
  for (size_t i = 0; i < dirs.size(); ++i) {
    const auto& d = dirs[i];
    std::error_code ec;
    for (size_t j = 0; j < i; ++j)
      if (fs::equivalent(d, dirs[j], ec))
        throw std::invalid_argument(d + ": the same session directory as " + dirs[j] +
                                    ": give each session once");
    std::ifstream meta(fs::path(d) / "session.json");
    const auto j = nlohmann::json::parse(meta, nullptr, false);
    if (j.is_object() && j.contains("session_id") && j["session_id"].is_string()) {
      const std::string id = j["session_id"].get<std::string>();
      const auto [it, fresh] = session_ids.emplace(id, d);
      if (!fresh)
        throw std::invalid_argument(d + ": session '" + id + "' is also " + it->second +
                                    " (a copy?): give each session once");
    }
  }
  for (const auto& d : dirs) {
    auto s = read_session(d);
    trials.insert(trials.end(), s.begin(), s.end());
  }
  // A report of nothing (a session aborted before its first trial) exited 0 with an empty
  // metrics.csv and "{}" statistics. A session with questionnaires only (tlx.csv) is something.
  const bool any_tlx = std::any_of(dirs.begin(), dirs.end(), [](const std::string& d) {
    std::error_code ec;
    return fs::exists(fs::path(d) / "tlx.csv", ec);
  });
  if (trials.empty() && !any_tlx)
    throw std::invalid_argument(
        (dirs.size() == 1 ? dirs.front() + ": trials.csv lists" : "the sessions' trials.csv list") +
        std::string(" no trial and no session has a tlx.csv: nothing to report"));
  const fs::path figures_dir = fs::path(opt.out_dir) / "figures";
  const auto run_started = remove_previous_figures(figures_dir);
  fs::create_directories(figures_dir);
  // 1. Metrics of every trial.
  std::map<std::string, analysis::Path> paths;
  size_t failed = 0;
  for (size_t i = 0; i < trials.size(); ++i) {
    auto& e = trials[i];
    if (progress) progress(i, trials.size(), e.trial_id);
    try {
      const auto trial = analysis::load_trial(e.trial_file, analysis::min_samples(opt.analysis));
      if (e.task == "drawing") {
        if (!paths.count(e.path_file)) paths[e.path_file] = analysis::load_path(e.path_file);
        e.metrics = analysis::analyze_drawing(trial, paths[e.path_file], opt.analysis);
      } else {
        e.metrics = analysis::analyze_reaching(trial, opt.analysis);
      }
    } catch (const std::exception& ex) {
      e.error = ex.what();
      ++failed;
    }
  }
  if (progress) progress(trials.size(), trials.size(), "metrics done");
  const std::string metrics_csv = (fs::path(opt.out_dir) / "metrics.csv").string();
  {
    std::ofstream out(metrics_csv);
    out << "session,trial_id,participant,arm,task,size,speed,repetition";
    for (const auto& c : metric_columns()) out << "," << c;
    out << ",error\n";
    for (const auto& e : trials) {
      out << fs::path(e.session_dir).filename().string() << "," << e.trial_id << ","
          << e.participant << "," << e.arm << "," << e.task << "," << e.size << "," << e.speed
          << "," << e.repetition;
      for (double v : metric_values(e.metrics))
        out << "," << (e.error.empty() ? analysis::format_number(v, "") : "");
      std::string err = e.error;
      for (char& c : err)
        if (c == ',' || c == '\n') c = ';';
      out << "," << err << "\n";
    }
  }
  // 2. Statistics per task, natural vs prosthesis.
  const auto table = util::read_csv(metrics_csv);
  std::string html_stats, json = "{";
  std::vector<std::string> bar_pngs;
  // (task, metric) -> its comparisons, for the paper's composite figures.
  std::map<std::pair<std::string, std::string>, std::vector<analysis::GroupComparison>> compared;
  std::string group_names[2];
  const std::string shown_format = std::find(opt.style.formats.begin(), opt.style.formats.end(),
                                             "png") != opt.style.formats.end()
                                       ? "png"
                                   : opt.style.formats.empty() ? "png"
                                                               : opt.style.formats.front();
  auto bar_group = [](const analysis::GroupComparison& g, const std::string& task) {
    BarGroup b;
    // Drawing: speed on the first line, size on the second (the paper's order: sorted).
    if (task == "drawing" && g.by_values.size() == 2) {
      b.label = g.by_values[1];
      b.sublabel = g.by_values[0];
    } else {
      for (const auto& v : g.by_values) b.label += (b.label.empty() ? "" : " ") + v;
      if (b.label.empty()) b.label = "all";
    }
    for (int i = 0; i < 2; ++i) b.mean[i] = g.mean[i], b.sd[i] = g.sd[i];
    b.stars = analysis::stars(g.test.p);
    return b;
  };
  for (const std::string task : {"drawing", "reaching"}) {
    util::CsvTable sub = table;
    sub.rows.clear();
    sub.lines.clear();
    const size_t task_col = *table.find("task");
    for (size_t r = 0; r < table.rows.size(); ++r)
      if (table.rows[r][task_col] == task) {
        sub.rows.push_back(table.rows[r]);
        sub.lines.push_back(table.lines[r]);
      }
    if (sub.rows.empty()) continue;
    json += std::string(json.size() > 1 ? ", " : "") + "\"" + task + "\": {";
    bool first_metric = true;
    const auto& names =
        task == "drawing"
            ? std::vector<std::string>(std::begin(kDrawingStats), std::end(kDrawingStats))
            : std::vector<std::string>(std::begin(kReachingStats), std::end(kReachingStats));
    for (const auto& metric : names) {
      analysis::StatsRequest req{metric, "arm", {}};
      if (task == "drawing") req.by = {"size", "speed"};
      std::vector<analysis::GroupComparison> rows;
      try {
        rows = analysis::compare_groups(sub, req);
      } catch (const std::invalid_argument&) {
        continue;  // one arm only: nothing to compare
      }
      json += std::string(first_metric ? "" : ", ") + "\"" + metric +
              "\": " + analysis::comparisons_json(rows, req);
      first_metric = false;
      std::string title = task;
      title.append(": ").append(metric);
      html_stats.append("<h3>").append(title).append("</h3><pre>");
      html_stats.append(detail::xml_escape(analysis::comparisons_table(rows, req)))
          .append("</pre>\n");
      compared[{task, metric}] = rows;
      if (!rows.empty())
        for (int i = 0; i < 2; ++i) group_names[i] = analysis::group_label(rows[0].groups[i]);
      if (opt.figures && !rows.empty()) {
        std::vector<BarGroup> groups;
        groups.reserve(rows.size());
        for (const auto& g : rows) groups.push_back(bar_group(g, task));
        const std::string base = "figures/bars_" + task + "_" + metric;
        plot_bars(
            (fs::path(opt.out_dir) / base).string(), opt.style,
            std::string(task == "drawing" ? "Drawing" : "Reaching") + ": " + metric_label(metric),
            metric_label(metric), group_names, groups);
        bar_pngs.push_back(base + "." + shown_format);
      }
    }
    json += "}";
  }
  // The NASA-TLX of the sessions that asked it (tlx.csv): its figure, statistics and section.
  const WorkloadSection workload = report_workload(dirs, opt, shown_format);
  if (workload.present)
    json += std::string(json.size() > 1 ? ", " : "") + "\"workload_tlx\": " + workload.stats.dump();
  json += "}\n";
  std::ofstream(fs::path(opt.out_dir) / "stats.json") << json;
  // The paper's composite figures (named after them), from the same comparisons.
  std::vector<std::pair<std::string, std::string>> composite_pngs;  // (caption, file)
  if (opt.figures) {
    auto panel = [&](const std::string& task, const std::string& metric, const std::string& size) {
      BarPanel p;
      p.ylabel = metric_label(metric);
      p.title = size.empty() ? metric_label(metric) : size + " path";
      for (const auto& g : compared[{task, metric}])
        if (size.empty() || (!g.by_values.empty() && g.by_values[0] == size)) {
          BarGroup b = bar_group(g, task);
          b.sublabel.clear();  // the size is the panel's
          p.groups.push_back(b);
        }
      return p;
    };
    auto sizes = [&]() {
      // From every drawing metric: one may have no values (e.g. no trial completed).
      std::vector<std::string> out;
      for (const auto& [key, rows] : compared)
        if (key.first == "drawing")
          for (const auto& g : rows)
            if (!g.by_values.empty() &&
                std::find(out.begin(), out.end(), g.by_values[0]) == out.end())
              out.push_back(g.by_values[0]);
      std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
        return analysis::paper_rank(a) < analysis::paper_rank(b);
      });
      return out;
    };
    auto write = [&](const std::string& name, const std::string& caption, int rows, int cols,
                     const std::vector<BarPanel>& panels) {
      bool any = false;
      for (const auto& p : panels) any = any || !p.groups.empty();
      if (!any) return;
      const std::string base = "figures/" + name;
      plot_bar_panels((fs::path(opt.out_dir) / base).string(), opt.style, rows, cols, panels,
                      group_names);
      composite_pngs.push_back({caption, base + "." + shown_format});
    };
    const auto drawing_sizes = sizes();
    if (!drawing_sizes.empty()) {
      std::vector<BarPanel> fig6, fig7;
      for (const auto& size : drawing_sizes) {
        for (const char* m : {"completion_time_s", "precision_mm"})
          fig6.push_back(panel("drawing", m, size)), fig6.back().title += ": " + metric_label(m);
        for (const char* joint : {"trunk", "shoulder", "elbow"})
          for (const char* kind : {"rom_", "total_movement_"}) {
            const std::string m = std::string(kind) + joint + "_deg";
            fig7.push_back(panel("drawing", m, size));
            fig7.back().title += ": " + metric_label(m);
          }
      }
      const int n = static_cast<int>(drawing_sizes.size());
      write("fig6_drawing_performance",
            "Fig. 6: drawing performance, completion time and precision per size and speed", n, 2,
            fig6);
      write("fig7_drawing_posture",
            "Fig. 7: drawing posture, range of motion and total movement per joint", 3 * n, 2,
            fig7);
    }
    std::vector<BarPanel> fig9, fig10;
    for (const char* m : {"completion_time_s", "path_length_ratio", "sparc"})
      fig9.push_back(panel("reaching", m, ""));
    for (const char* joint : {"trunk", "shoulder", "elbow"})
      for (const char* kind : {"rom_", "total_movement_"})
        fig10.push_back(panel("reaching", std::string(kind) + joint + "_deg", ""));
    write("fig9_reaching_performance",
          "Fig. 9: reaching performance, completion time, path length ratio and SPARC", 1, 3, fig9);
    write("fig10_reaching_kinematics",
          "Fig. 10: reaching joint kinematics, range of motion and total movement per joint", 3, 2,
          fig10);
  }
  // 3. Per-trial figures: joint angles + ribbon, path overlays, reaching projections.
  std::vector<std::pair<std::string, std::string>> trial_pngs;  // (caption, file)
  if (opt.figures) {
    std::set<std::string> done;
    std::map<std::string, std::vector<const TrialEntry*>> overlays;  // participant/arm/size
    std::map<std::string, std::vector<const TrialEntry*>> rounds;    // participant (reaching)
    for (const auto& e : trials) {
      if (!e.error.empty()) continue;
      if (e.task == "drawing")
        overlays[e.participant + "_" + e.arm + "_" + e.size].push_back(&e);
      else
        rounds[e.participant].push_back(&e);
    }
    auto load = [&](const TrialEntry& e) {
      return analysis::filter_trial(analysis::load_trial(e.trial_file, 0), opt.analysis);
    };
    size_t step = 0;
    const size_t total = overlays.size() + rounds.size();
    for (const auto& [key, list] : overlays) {
      if (progress) progress(step++, total, "figures " + key);
      std::vector<Series> series;
      const auto& path = paths[list.front()->path_file];
      series.push_back({"path", path.x_m, path.y_m, 6});
      std::set<std::string> speeds;
      const TrialEntry* angles = nullptr;
      for (const auto* e : list) {
        if (speeds.count(e->speed)) continue;  // first repetition of each speed
        speeds.insert(e->speed);
        const auto f = load(*e);
        const int colour = e->speed == "SLOW" ? 5 : e->speed == "FAST" ? 2 : 3;
        Series s{e->speed + " (" + e->trial_id + ")", {}, {}, colour};
        for (size_t i = 0; i < f.size(); ++i)
          if (f.z_m[i] <= opt.analysis.pen_down_max_m) {
            s.x.push_back(f.x_m[i]);
            s.y.push_back(f.y_m[i]);
          }
        series.push_back(std::move(s));
        if (!angles || e->speed == "MEDIUM") angles = e;
      }
      const std::string png = "figures/paths_" + key;
      plot_xy((fs::path(opt.out_dir) / png).string(), opt.style, "pen paths " + key,
              "pen x on the surface (m)", "pen y on the surface (m)", series, true);
      trial_pngs.push_back({"Path overlay " + key, png + "." + shown_format});
      const auto f = load(*angles);
      const std::string apng = "figures/angles_" + key;
      plot_joint_angles((fs::path(opt.out_dir) / apng).string(), opt.style,
                        "joint angles " + angles->trial_id + " (" + angles->speed + ")", f,
                        elbow_active(f));
      trial_pngs.push_back({"Joint angles " + angles->trial_id, apng + "." + shown_format});
    }
    for (const auto& [participant, list] : rounds) {
      if (progress) progress(step++, total, "figures reaching " + participant);
      std::vector<analysis::Trial> shown;
      std::vector<int> colours;
      std::set<std::string> arms;
      for (const auto* e : list)
        if (!arms.count(e->arm)) {
          arms.insert(e->arm);
          shown.push_back(load(*e));
          colours.push_back(e->arm == "natural" ? 5 : 2);
        }
      const char* axes[3][2] = {{"x", "y"}, {"x", "z"}, {"y", "z"}};
      for (auto& ax : axes) {
        std::vector<Series> series;
        size_t k = 0;
        for (const auto* e : list) {
          if (k >= shown.size()) break;
          if (series.size() && series.back().label == e->arm) continue;
          const auto& t = shown[k];
          auto pick = [&](const char* a) {
            return a[0] == 'x' ? t.x_m : a[0] == 'y' ? t.y_m : t.z_m;
          };
          series.push_back({e->arm, pick(ax[0]), pick(ax[1]), colours[k]});
          ++k;
        }
        const std::string png = "figures/reaching_" + participant + "_" + ax[0] + ax[1];
        plot_xy((fs::path(opt.out_dir) / png).string(), opt.style,
                "reaching " + participant + " (" + ax[0] + "-" + ax[1] + ")",
                std::string("pen ") + ax[0] + " (m)", std::string("pen ") + ax[1] + " (m)", series,
                true);
        trial_pngs.push_back(
            {"Reaching " + participant + " " + ax[0] + "-" + ax[1], png + "." + shown_format});
      }
    }
    // The paper's Fig. 3 for recorded line trials: per participant, the first of each arm.
    // participant -> (column order, label) -> its first trial
    std::map<std::string, std::map<std::pair<int, std::string>, const TrialEntry*>> lines;
    for (const auto& e : trials)
      if (is_line_trial(e)) {  // drawn even if its metrics could not be computed
        const auto [label, order] = line_arm(e);
        lines[e.participant].insert({{order, label}, &e});  // keeps the first
      }
    for (const auto& [participant, list] : lines) {
      std::vector<LineColumn> columns;
      for (const auto& [key, e] : list) {
        const int colours[4] = {9, 11, 4, 5};  // CCC purple, CEAC dark red, other, natural blue
        try {
          columns.push_back(line_column(key.second, analysis::load_trial(e->trial_file, 0),
                                        colours[key.first], opt.analysis));
        } catch (const std::exception&) {
          continue;  // unreadable: listed under "Trials not analysed"
        }
        if (e->arm == "natural") columns.back().motor_active.clear();  // no motor
      }
      if (columns.empty()) continue;
      const std::string base = "figures/fig3_line_demonstration_" + participant;
      plot_line_demonstration((fs::path(opt.out_dir) / base).string(), opt.style,
                              "line, participant " + participant, columns,
                              line_marks(list.begin()->second->path_file));
      composite_pngs.push_back({"Fig. 3: the line demonstration, participant " + participant +
                                    " (pen path in the y-z plane, position and velocity, joint "
                                    "angles with the motor-active ribbon)",
                                base + "." + shown_format});
    }
    // The paper's Fig. 8: one reaching round per arm (the first) in 3-D, with the targets.
    for (const auto& [participant, list] : rounds) {
      std::vector<Path3> paths;
      std::vector<ReachTarget> targets;
      bool estimated = false;
      std::set<std::string> arms;
      for (const auto* e : list) {
        if (arms.count(e->arm)) continue;
        arms.insert(e->arm);
        const auto t = load(*e);
        // The controller that ran it where the session says (else the study's CEAC).
        const std::string arm = e->arm != "natural" && !e->controller_mode.empty()
                                    ? e->arm + " (" + line_arm(*e).first + ")"
                                    : analysis::group_label(e->arm);
        paths.push_back(
            {arm + ", " + e->trial_id, t.x_m, t.y_m, t.z_m, e->arm == "natural" ? 5 : 2});
        if (targets.empty()) {
          const std::string layout = layout_file(*e);
          estimated = layout.empty();
          targets = estimated ? targets_from_trial(t) : load_targets(layout);
        }
      }
      const std::string base = "figures/fig8_reaching_paths_" + participant;
      plot_reaching_3d((fs::path(opt.out_dir) / base).string(), opt.style,
                       "reaching, participant " + participant +
                           (estimated ? " (targets: pen at acquisition)" : ""),
                       targets, paths);
      composite_pngs.push_back(
          {"Fig. 8: reaching pen paths in 3-D with the nine targets (1 cm "
           "spheres), participant " +
               participant +
               (estimated ? "; no layout in the session: targets placed "
                            "where the pen acquired them"
                          : ""),
           base + "." + shown_format});
    }
    if (progress) progress(total, total, "figures done");
  }
  // 4. The HTML page.
  std::ofstream html(fs::path(opt.out_dir) / "index.html");
  html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>CEAC report</title>"
          "<style>body{font-family:sans-serif;max-width:1200px;margin:auto}img{max-width:100%;"
          "margin:4px;border:1px solid #ddd}pre{background:#f6f6f6;padding:6px}</style></head>"
          "<body>\n<h1>CEAC study report</h1>\n<p>"
       << trials.size() << " trials from " << dirs.size() << " session(s); " << failed
       << " could not be analysed. Metrics of every trial: <a href=\"metrics.csv\">metrics.csv"
          "</a>; statistics: <a href=\"stats.json\">stats.json</a> (Welch t-test per condition, "
          "repetitions beyond 3 SD excluded; ns p&gt;0.05, * p&le;0.05, ** p&le;0.01, *** "
          "p&le;0.001, n/a: no test possible, e.g. n = 1). Groups: natural arm vs "
          "prosthesis (CEAC).</p>\n";
  if (failed) {
    html << "<h2>Trials not analysed</h2><ul>";
    for (const auto& e : trials)
      if (!e.error.empty())
        html << "<li>" << detail::xml_escape(e.trial_file + ": " + e.error) << "</li>";
    html << "</ul>\n";
  }
  if (!composite_pngs.empty()) {
    // In the paper's order: "Fig. 3: ..." before "Fig. 6: ...".
    std::stable_sort(composite_pngs.begin(), composite_pngs.end(),
                     [](const auto& a, const auto& b) {
                       return std::atoi(a.first.c_str() + 5) < std::atoi(b.first.c_str() + 5);
                     });
    html << "<h2>The paper's figures</h2>\n";
    for (const auto& [caption, png] : composite_pngs)
      html << "<figure><img src=\"" << png << "\"><figcaption>" << detail::xml_escape(caption)
           << "</figcaption></figure>\n";
  }
  html << "<h2>Natural arm vs prosthesis (CEAC)</h2>\n";
  for (const auto& png : bar_pngs) html << "<img src=\"" << png << "\">\n";
  html << workload.html;
  html << "<h2>Trials</h2>\n";
  for (const auto& [caption, png] : trial_pngs)
    html << "<figure style=\"display:inline-block\"><img src=\"" << png << "\"><figcaption>"
         << detail::xml_escape(caption) << "</figcaption></figure>\n";
  html << "<h2>Statistics</h2>\n" << html_stats << "</body></html>\n";
  list_figures(figures_dir, run_started);
  return failed;
}

}  // namespace ceac::report
