// A process-wide request to stop training, as at a time limit (TrainOptions::deadline): a running
// run ends after the update in progress (its checkpoint written, no final evaluation) and no new run
// starts, so that --resume continues with the results of an uninterrupted run. The apps' SIGINT and
// SIGTERM handler (apps/interrupt.h) makes it; the trainer and the job pool read it.
#pragma once

namespace ir2l::rl {

void request_stop();  // async-signal-safe
bool stop_requested();
void clear_stop_request();  // e.g. between the runs of a test

}  // namespace ir2l::rl
