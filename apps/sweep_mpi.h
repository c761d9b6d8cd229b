// ir2l sweep --mpi and ir2l pipeline --mpi: a sweep's jobs (rl::SweepSession) or a pipeline's runs
// (rl::PipelineSession) as one MPI work queue over MPI_COMM_WORLD (docs/SWEEPS.md). This header does not include mpi.h;
// apps/sweep_mpi.cc is the only file that does.
#pragma once

#include "rl/pipeline.h"
#include "rl/sweep.h"

namespace ir2l::apps {

// Runs one sweep on every rank (MPI_Init_thread ... MPI_Finalize inside). Rank 0 checks the options,
// prepares DIR (sweep.json before any work) and hands the jobs out one at a time, lowest ready job
// first, to the other ranks and to a job thread of its own: Phase 1 and the baselines, then a trial
// once Phase 1 has finished. It rewrites DIR/sweep.csv after every finished trial and at the end.
// The other ranks run the jobs they are sent into DIR (a folder every rank sees) and report back.
// Waiting ranks probe and sleep, they do not spin. Any error, on any rank: one line on stderr
// (from rank 0 when it can still be told), then MPI_Abort with code 2 (bad input, before any job)
// or 1 (a job that failed while running). Returns true on rank 0.
bool run_sweep_mpi(const rl::SweepOptions& opt);

// The same queue over a pipeline's selected runs (all, or --only / --shard's), each after the runs it
// starts from: rank 0 prepares DIR, hands out the runs and writes summary.json at the end (into
// *report); messages name `ir2l pipeline`. Returns true on rank 0.
bool run_pipeline_mpi(const rl::PipelineOptions& opt, rl::PipelineReport* report);

}  // namespace ir2l::apps
