// Compiled (syntax only) by the header-reachability tests in tests/CMakeLists.txt: it must
// compile with ceac_kinematics' include root and fail with any other library's.
#include "kinematics/trunk_angle.hpp"
