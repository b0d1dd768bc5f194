#pragma once
// The service edge between the pure task types and the DDS ones: the only place that maps
// tasks::Phase to and from msg::TaskPhase (the task server publishes it, ceac-sim reads it).
#include "Task.h"
#include "tasks/phase.hpp"

namespace ceac::tasks {

msg::TaskPhase to_msg(Phase phase);
Phase from_msg(msg::TaskPhase phase);

}  // namespace ceac::tasks
