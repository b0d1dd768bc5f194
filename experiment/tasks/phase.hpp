#pragma once
// The task server's trial phase: the one pure phase type (the task session and the simulated
// participant use it; the service edge maps it to msg::TaskPhase in services/task/task_msg.hpp).

namespace ceac::tasks {

enum class Phase { kIdle, kLoaded, kWaiting, kRunning, kFinished, kAborted };
const char* phase_name(Phase phase);

}  // namespace ceac::tasks
