// Task presets: text files (TOML) that override TaskParams fields by name, starting from MODEL.md's
// defaults of the task they name. Every key is checked: an unknown key, a wrong type or an
// out-of-range value is an error naming file, line and key. data/tasks/*.toml are the shipped ones.
#pragma once

#include <stdexcept>
#include <string>

#include "sim/task_params.h"

namespace ir2l::sim {

// one-line, user-facing error: "<file>:<line>: <message>"
struct PresetError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

TaskParams load_task_preset(const std::string& path);
TaskParams parse_task_preset(const std::string& text, const std::string& source_name);

// the preset text that reproduces `params` (written into run folders as the resolved config)
std::string task_preset_text(const TaskParams& params);

}  // namespace ir2l::sim
