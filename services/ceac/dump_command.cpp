// ceac dump: a recording's samples with every field by name, decoded with the generated types
// (JSON lines or CSV), for Python / MATLAB without the IDL (docs/data-formats.md).
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "recording/dump.hpp"
#include "recording/store.hpp"

namespace ceac::cli {

namespace {
struct DumpArgs {
  std::string db;
  std::vector<std::string> topics;
  std::string format = "jsonl";
  std::string output;  // "" = stdout
  bool list_topics = false;
  std::string table;  // "" = the samples
};

void report(const recording::DumpResult& r) {
  uint64_t n = 0;
  for (const auto& [topic, count] : r.samples) n += count;
  std::cerr << "ceac dump: " << n << " samples of " << r.samples.size() << " topics";
  if (r.undecodable) std::cerr << ", " << r.undecodable << " undecodable";
  if (r.unknown_topic) std::cerr << ", " << r.unknown_topic << " of unknown topics skipped";
  std::cerr << "\n";
}

int run_dump(const DumpArgs& args) {
  const std::string db = recording::resolve_db_path(args.db);
  // An --output naming the recording (or its -wal / -shm) was truncated before it was read: the
  // whole recording gone, and "database disk image is malformed" the only word said.
  std::error_code ec;
  for (const char* part : {"", "-wal", "-shm"})
    if (!args.output.empty() && std::filesystem::equivalent(args.output, db + part, ec))
      throw std::invalid_argument("--output " + args.output + " is the recording " + db + part +
                                  ": it would be overwritten; give another file");
  // A misspelt --topic in JSON lines was "0 samples of 0 topics" with exit 0 (CSV refused it).
  const auto known = recording::dumpable_topics();
  for (const auto& topic : args.topics)
    if (std::find(known.begin(), known.end(), topic) == known.end())
      throw std::invalid_argument("unknown topic '" + topic + "' (ceac dump --list-topics)");
  recording::StoreReader store(db);
  if (args.list_topics) {
    for (const auto& t : store.topics())
      std::cout << t.name << ' ' << t.type << ' ' << store.count(t.name) << '\n';
    return 0;
  }
  if (!args.table.empty()) {
    // A table other than samples (gaps, logger_runs): one row per line, every column.
    uint64_t rows = 0;
    if (args.output.empty()) {
      rows = recording::dump_table(store, args.table, args.format == "csv", std::cout);
    } else {
      std::ofstream out(args.output);
      if (!out) throw std::runtime_error("cannot write '" + args.output + "'");
      rows = recording::dump_table(store, args.table, args.format == "csv", out);
    }
    std::cerr << "ceac dump: " << rows << " rows of table " << args.table << "\n";
    return 0;
  }
  recording::DumpResult total;
  auto add = [&](const recording::DumpResult& r) {
    for (const auto& [t, n] : r.samples) total.samples[t] += n;
    total.undecodable += r.undecodable;
    total.unknown_topic += r.unknown_topic;
  };
  if (args.format == "jsonl") {
    if (args.output.empty()) {
      add(recording::dump_jsonl(store, args.topics, std::cout));
    } else {
      std::ofstream out(args.output);
      if (!out) throw std::runtime_error("cannot write '" + args.output + "'");
      add(recording::dump_jsonl(store, args.topics, out));
    }
  } else if (args.topics.size() == 1 && !std::filesystem::is_directory(args.output)) {
    if (args.output.empty()) {
      add(recording::dump_csv(store, args.topics[0], std::cout));
    } else {
      std::ofstream out(args.output);
      if (!out) throw std::runtime_error("cannot write '" + args.output + "'");
      add(recording::dump_csv(store, args.topics[0], out));
    }
  } else {
    // Several tables: one file per topic in the --output directory.
    if (args.output.empty())
      throw std::runtime_error("--format csv of several topics needs --output DIR");
    std::filesystem::create_directories(args.output);
    std::vector<std::string> topics = args.topics;
    if (topics.empty())
      for (const auto& t : store.topics()) topics.push_back(t.name);
    for (const auto& topic : topics) {
      if (args.topics.empty() && std::find(known.begin(), known.end(), topic) == known.end()) {
        total.unknown_topic += store.count(topic);
        continue;
      }
      const auto file = std::filesystem::path(args.output) / recording::csv_file_name(topic);
      std::ofstream out(file);
      if (!out) throw std::runtime_error("cannot write '" + file.string() + "'");
      add(recording::dump_csv(store, topic, out));
    }
  }
  report(total);
  return total.undecodable ? 3 : 0;
}
}  // namespace

void add_dump_command(CLI::App& app, Run& run) {
  auto args = std::make_shared<DumpArgs>();
  CLI::App* cmd =
      app.add_subcommand("dump", "Write a recording's samples, every field by name (JSONL / CSV)");
  cmd->add_option("DB", args->db, "Recording (recording.db, or the session directory)")->required();
  cmd->add_option("--topic", args->topics, "Topic name (repeatable; default: every topic)");
  cmd->add_option("--format", args->format, "jsonl (one object per sample) or csv (per topic)")
      ->check(CLI::IsMember({"jsonl", "csv"}));
  cmd->add_option("--output", args->output,
                  "File (default: stdout); a directory for CSV of several topics");
  cmd->add_flag("--list-topics", args->list_topics, "List the recorded topics, types and counts");
  cmd->add_option("--table", args->table,
                  "Write this table instead of the samples: gaps (stream silences, logger "
                  "restarts) or logger_runs")
      ->check(CLI::IsMember(recording::dumpable_tables()));
  cmd->callback([args, &run] { run = [args] { return run_dump(*args); }; });
}

}  // namespace ceac::cli
