// The subcommands of `ir2l`. Each registers its options on the app and runs through run_command,
// which turns any error into one line on stderr and an exit code: 2 for bad input and usage
// (std::invalid_argument, ConfigError, OutputError, CheckpointError, PresetError, LayoutError, and
// the io errors about a named file, RolloutError and MetricsError; CLI11's parse errors in main), 1
// for a failure while running (anything else: a run that diverged or failed, an HDF5 error).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "sim/task_params.h"

namespace ir2l::apps {

void add_replay_command(CLI::App& app);
void add_rollout_command(CLI::App& app);
void add_train_command(CLI::App& app);
void add_pipeline_command(CLI::App& app);
void add_eval_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_sweep_command(CLI::App& app);
void add_checkpoint_command(CLI::App& app);

// runs `body`; prints "ir2l <name>: <what>" and exits with exit_code_of(e) on any exception
void run_command(const std::string& name, const std::function<void()>& body);
int exit_code_of(const std::exception& e);
// the --help footer of every command
extern const char* const kExitCodes;

// exit code of a train / pipeline / sweep stopped at its --stop-after limit or on an interrupt (resumable)
constexpr int kExitStopped = 3;
// seconds of a duration flag: "3600", "3600s", "90m", "2.5h"; std::invalid_argument naming the flag
double parse_duration(const std::string& flag, const std::string& text);

// task from --task NAME or --preset FILE (the preset wins)
sim::TaskParams resolve_task(const std::string& task_name, const std::string& preset_path);

}  // namespace ir2l::apps
