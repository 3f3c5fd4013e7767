#pragma once
// Ctrl-C / SIGTERM: the handler only sets a flag; the run loop stops at the end of the step,
// writes what it has and says so.
#include <atomic>

namespace rainflood::app {

void install_stop_handlers();
bool stop_requested();
int stop_signal();  ///< the signal that asked, 0 if none

}  // namespace rainflood::app
