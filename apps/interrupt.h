// SIGINT (Ctrl-C) and SIGTERM during `ir2l train`, `pipeline` and `sweep`: the first asks the runs to
// stop after the update in progress (rl/stop_request.h; the command then exits kExitStopped and
// --resume, for a sweep the same command, continues), the second ends the process at once (the
// default action again). A signal that the process was started ignoring (a background job of a
// non-interactive shell ignores SIGINT) stays ignored.
#pragma once

namespace ir2l::apps {

void stop_on_interrupt();

}  // namespace ir2l::apps
