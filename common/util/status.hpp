#pragma once
// The one error idiom for recoverable failures: a hardware call, a read or a write inside a
// loop, anything the caller must handle and go on. (Errors at start-up are exceptions, caught
// in main; see CONTRIBUTING.md.)
//
//   util::Status write(double v);                  if (auto s = elbow.write(v); !s.ok()) ...
//   util::Expected<Reading> read();                auto r = sensor.read(); if (!r) log(r.status())
//
// A Status is ok, or holds the reason in words that name what is wrong. It never throws.
#include <optional>
#include <string>
#include <utility>

namespace ceac::util {

class [[nodiscard]] Status {
 public:
  Status() = default;  ///< ok
  static Status error(std::string message) { return Status(std::move(message)); }

  bool ok() const { return !message_.has_value(); }
  explicit operator bool() const { return ok(); }
  /// The reason; empty when ok.
  const std::string& message() const {
    static const std::string kNone;
    return message_ ? *message_ : kNone;
  }
  /// The same failure with what the caller was doing in front ("elbow activate: ...").
  Status context(const std::string& what) const {
    return ok() ? Status() : Status(what + ": " + *message_);
  }

 private:
  explicit Status(std::string message) : message_(std::move(message)) {}
  std::optional<std::string> message_;
};

inline Status ok_status() { return Status(); }
inline Status error_status(std::string message) { return Status::error(std::move(message)); }

/// A value, or the Status that says why there is none.
template <typename T>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : value_(std::move(value)) {}  // NOLINT(google-explicit-constructor)
  /// `error` must not be ok (an ok Status without a value is a programming error: it is
  /// turned into a failure that says so, rather than a value out of nowhere).
  Expected(Status error)  // NOLINT(google-explicit-constructor)
      : status_(error.ok() ? Status::error("Expected built from an ok Status without a value")
                           : std::move(error)) {}

  bool ok() const { return value_.has_value(); }
  explicit operator bool() const { return ok(); }
  const Status& status() const { return status_; }
  const T& value() const& { return *value_; }
  T& value() & { return *value_; }
  T&& value() && { return std::move(*value_); }
  const T& operator*() const& { return *value_; }
  T& operator*() & { return *value_; }
  const T* operator->() const { return &*value_; }
  T* operator->() { return &*value_; }
  T value_or(T fallback) const { return value_ ? *value_ : std::move(fallback); }

 private:
  std::optional<T> value_;
  Status status_;
};

}  // namespace ceac::util
