#pragma once
// The one main() of every service: start-up errors are exceptions, caught here, printed with the
// service's name, exit code 1.
#include <exception>
#include <iostream>

#include "util/logging.hpp"

namespace ceac::util {

template <typename Run>
int guarded_main(const char* service, Run run, int argc, char** argv) {
  int code = 1;
  try {
    code = run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << service << ": error: " << e.what() << "\n";
  }
  flush_logging();
  return code;
}

}  // namespace ceac::util
