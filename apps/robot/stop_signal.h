// SIGINT/SIGTERM -> an atomic flag that every mode polls (modes.h stop_requested()): the
// loop holds, flushes and closes devices instead of dying mid-command. A second signal of
// the same kind gets the default action (a stuck program can still be interrupted).
#pragma once

namespace omni::robot {

void install_stop_handlers();
// What the handlers do; tests call it to stop a run.
void request_stop() noexcept;
void clear_stop_request() noexcept;

}  // namespace omni::robot
