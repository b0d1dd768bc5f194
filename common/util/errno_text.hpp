#pragma once
// The text of an errno value, safe to call from any thread (std::strerror may return a buffer
// shared between threads; clang-tidy's concurrency-mt-unsafe flags it).
#include <cerrno>
#include <string>

namespace ceac::util {

/// "No such file or directory" for ENOENT; "Unknown error N" for a value glibc does not know.
std::string errno_text(int err);

}  // namespace ceac::util
