#include "util/logging.hpp"

#include <spdlog/async.h>
#include <spdlog/sinks/rotating_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>

#include <stdexcept>
#include <vector>

namespace ceac::util {

std::shared_ptr<spdlog::logger> setup_logging(const std::string& name, const LogOptions& options) {
  const auto level = spdlog::level::from_str(options.level);
  if (level == spdlog::level::off && options.level != "off")
    throw std::runtime_error("log level '" + options.level +
                             "' is unknown (trace, debug, info, warn, error, critical, off)");
  std::vector<spdlog::sink_ptr> sinks;
  // Console to stderr so that stdout stays clean for JSON / CSV output of the tools.
  sinks.push_back(std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  if (!options.file.empty()) {
    try {
      sinks.push_back(std::make_shared<spdlog::sinks::rotating_file_sink_mt>(
          options.file, options.max_file_bytes, options.max_files));
    } catch (const spdlog::spdlog_ex& e) {
      throw std::runtime_error("cannot open log file '" + options.file + "': " + e.what());
    }
  }
  std::shared_ptr<spdlog::logger> logger;
  if (options.non_blocking) {
    if (!spdlog::thread_pool()) spdlog::init_thread_pool(8192, 1);
    logger = std::make_shared<spdlog::async_logger>(name, sinks.begin(), sinks.end(),
                                                    spdlog::thread_pool(),
                                                    spdlog::async_overflow_policy::overrun_oldest);
  } else {
    logger = std::make_shared<spdlog::logger>(name, sinks.begin(), sinks.end());
  }
  logger->set_level(level);
  logger->set_pattern("%Y-%m-%d %H:%M:%S.%e [%n] %^%l%$ %v");
  logger->flush_on(spdlog::level::warn);
  spdlog::drop(name);
  spdlog::register_logger(logger);
  spdlog::set_default_logger(logger);
  return logger;
}

void flush_logging() {
  spdlog::apply_all([](const std::shared_ptr<spdlog::logger>& l) { l->flush(); });
  spdlog::shutdown();  // joins the background thread once its queue is written
}

}  // namespace ceac::util
