#pragma once
// The one main() of every service: start-up errors are exceptions, caught here, printed with the
// service's name, exit code 1.
#include <exception>
#include <iostream>

namespace ceac::util {

template <typename Run>
int guarded_main(const char* service, Run run, int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << service << ": error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace ceac::util
