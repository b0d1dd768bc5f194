#pragma once
// gtest support for util::Status / util::Expected: `ASSERT_TRUE(IsOk(elbow.activate()))` fails
// with the Status' message, where ASSERT_TRUE(s.ok()) would only say "false".
#include <gtest/gtest.h>

#include "util/status.hpp"

namespace ceac::test {

inline ::testing::AssertionResult IsOk(const util::Status& s) {
  if (s.ok()) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "error: " << s.message();
}

template <typename T>
::testing::AssertionResult IsOk(const util::Expected<T>& e) {
  return IsOk(e.ok() ? util::Status() : e.status());
}

}  // namespace ceac::test
