#pragma once
// CLI11 checks for floating-point flags that refuse nan and inf.
//
//   app.add_option("--deadline", deadline_s)->check(util::finite_in(0.001, 5.0));
//   app.add_option("--speed", speed)->check(util::finite_positive());
//
// Why not CLI::Range / CLI::PositiveNumber: CLI11 2.1 tests `val < min || val > max`, and every
// comparison with NaN is false, so `--deadline nan` passes both and reaches the program, whose
// `if (deadline > 0)` then drops it without a word. Header-only: every tool links CLI11 already.
// The error CLI11 prints names the flag ("--deadline: value 'nan' is not a finite number").
#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <string>

namespace ceac::util {

namespace detail {
// `rule` is what the value must be ("in [0.001, 5]", "> 0"): the help text and the refusal.
inline CLI::Validator finite_check(double lo, double hi, bool lo_open, const std::string& rule) {
  auto check = [lo, hi, lo_open, rule](std::string& input) -> std::string {
    double value = 0.0;
    if (!CLI::detail::lexical_cast(input, value)) return "value '" + input + "' is not a number";
    if (!std::isfinite(value)) return "value '" + input + "' is not a finite number";
    const bool above_lo = lo_open ? value > lo : value >= lo;
    if (!above_lo || value > hi) return "value '" + input + "' must be " + rule;
    return {};
  };
  return CLI::Validator(check, rule);
}
}  // namespace detail

/// A finite number in [lo, hi], or in (lo, hi] when `lo_open`.
inline CLI::Validator finite_in(double lo, double hi, bool lo_open = false) {
  std::ostringstream rule;
  rule << "in " << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
  return detail::finite_check(lo, hi, lo_open, rule.str());
}

/// A finite number > 0.
inline CLI::Validator finite_positive() {
  return detail::finite_check(0.0, std::numeric_limits<double>::max(), true, "> 0");
}

/// A finite number > 0 and <= max (a time-out, a period, a rate): no 309-digit bound.
inline CLI::Validator finite_positive(double max) {
  std::ostringstream rule;
  rule << "in (0, " << max << "]";
  return detail::finite_check(0.0, max, true, rule.str());
}

/// A finite number >= 0.
inline CLI::Validator finite_non_negative() {
  return detail::finite_check(0.0, std::numeric_limits<double>::max(), false, ">= 0");
}

/// Any finite number (the sign has a meaning of its own).
inline CLI::Validator finite_number() {
  const double max = std::numeric_limits<double>::max();
  return detail::finite_check(-max, max, false, "finite");
}

/// A random seed: a decimal integer in [0, 2^64). CLI11 reads "-1" into a uint64_t as
/// 18446744073709551615 and caps a larger number at it, so `--seed -1` and `--seed 2^64` ran as
/// another seed without a word.
inline CLI::Validator seed_check() {
  auto check = [](std::string& input) -> std::string {
    // from_chars takes no sign, space or prefix for an unsigned type, and says out of range.
    uint64_t seed = 0;
    const char* end = input.data() + input.size();
    const auto [stop, error] = std::from_chars(input.data(), end, seed);
    if (input.empty() || error != std::errc() || stop != end)
      return "value '" + input + "' is not a seed (a decimal integer in [0, 2^64))";
    return {};
  };
  return CLI::Validator(check, "SEED");
}

/// A service's `--duration S` (0 = until SIGINT): the same flag, help and check in every service.
inline CLI::Option* add_duration_option(CLI::App& app, double& duration_s) {
  return app
      .add_option("--duration", duration_s, "Exit after this many seconds (0 = until SIGINT)")
      ->check(finite_non_negative());
}

}  // namespace ceac::util
