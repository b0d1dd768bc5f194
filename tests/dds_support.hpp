#pragma once
// DDS helpers for tests (support.hpp stays free of DDS): participants on the test's own domain.
#include <string>

#include "dds/participant.hpp"
#include "support.hpp"

namespace ceac::test {

/// A participant named `name` on `domain` (by default the one ctest gave this test executable,
/// so that tests run in parallel), with the built-in loopback set-up, unsecured.
inline dds::ParticipantOptions participant_options(const std::string& name,
                                                   int domain = test_domain()) {
  dds::ParticipantOptions o;
  o.domain_id = domain;
  o.name = name;
  return o;
}

}  // namespace ceac::test
