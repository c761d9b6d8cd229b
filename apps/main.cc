// ir2l: instinct-regulated RL at batch scale. Subcommands in apps/cmd_*.cc.
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <iostream>

#include "git_revision.h"  // generated at build time (cmake/GitRevision.cmake)
#include "apps/commands.h"
#include "common/atomic_file.h"
#include "io/metrics_writer.h"
#include "io/rollout_schema.h"
#include "kernels/simd.h"
#include "rl/checkpoint.h"
#include "rl/train_config.h"
#include "sim/layout.h"
#include "sim/task_preset.h"

namespace ir2l::apps {

const char* const kExitCodes =
    "Exit codes: 0 done; 2 bad input or usage (one line on stderr names the problem and where: a flag, a file, "
    "a key); 1 a failure while running (e.g. a training run that diverged or failed); 3 (train, pipeline, sweep) "
    "stopped at the --stop-after time limit or on Ctrl-C / SIGTERM (after the update in progress; a second one "
    "stops at once), continue with --resume (sweep: the same command again).";

int exit_code_of(const std::exception& e) {
  // a job of a pipeline or sweep that failed (rl/job_pool.h): the code of the job's own error
  if (const auto* job = dynamic_cast<const std::nested_exception*>(&e); job && job->nested_ptr()) {
    try {
      job->rethrow_nested();
    } catch (const std::exception& inner) {
      return exit_code_of(inner);
    } catch (...) {
    }
    return 1;
  }
  if (dynamic_cast<const std::invalid_argument*>(&e) || dynamic_cast<const rl::ConfigError*>(&e) ||
      dynamic_cast<const OutputError*>(&e) || dynamic_cast<const rl::CheckpointError*>(&e) ||
      dynamic_cast<const sim::PresetError*>(&e) || dynamic_cast<const sim::LayoutError*>(&e) ||
      dynamic_cast<const io::RolloutError*>(&e) || dynamic_cast<const io::MetricsError*>(&e))
    return 2;
  return 1;
}

void run_command(const std::string& name, const std::function<void()>& body) {
  try {
    body();
  } catch (const std::exception& e) {
    std::cerr << "ir2l " << name << ": " << e.what() << "\n";
    std::exit(exit_code_of(e));
  }
}

// a number with an optional unit (s, m, h: "90m", "2.5h", "3600"), or a sum of such terms with units
// in the order h, m, s ("2h10m", "1h30m15s"); positive in all
double parse_duration(const std::string& flag, const std::string& text) {
  const auto bad = [&] {
    return std::invalid_argument(flag + " '" + text +
                                 "': expected a positive duration such as 2.5h, 90m, 2h10m or 3600s");
  };
  const std::string units = "hms";
  double total = 0;
  std::size_t pos = 0, next_unit = 0;
  while (pos < text.size()) {
    if (!(std::isdigit(static_cast<unsigned char>(text[pos])) || text[pos] == '.')) throw bad();
    // decimal digits with an optional exponent ("1e-6"), not what else std::stod reads ("0x10")
    std::size_t end = text.find_first_not_of("0123456789.", pos);
    if (end != std::string::npos && (text[end] == 'e' || text[end] == 'E')) {
      std::size_t digits = end + 1;
      if (digits < text.size() && (text[digits] == '+' || text[digits] == '-')) ++digits;
      if (digits < text.size() && std::isdigit(static_cast<unsigned char>(text[digits])))
        end = text.find_first_not_of("0123456789", digits);
    }
    const std::string number = text.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    std::size_t used = 0;
    double v = -1;
    try {
      v = std::stod(number, &used);
    } catch (const std::exception&) {
      throw bad();
    }
    if (used != number.size()) throw bad();  // "1.2.3"
    pos += used;
    double scale = 1;
    if (pos < text.size()) {
      const std::size_t u = units.find(text[pos]);
      if (u == std::string::npos || u < next_unit) throw bad();
      scale = u == 0 ? 3600 : u == 1 ? 60 : 1;
      next_unit = u + 1;
      ++pos;
    } else if (next_unit > 0) {
      throw bad();  // "2h10": a bare number only on its own
    }
    if (!(v >= 0) || !std::isfinite(v)) throw bad();
    total += v * scale;
  }
  if (!(total > 0) || !std::isfinite(total)) throw bad();
  return total;
}

sim::TaskParams resolve_task(const std::string& task_name, const std::string& preset_path) {
  if (!preset_path.empty()) return sim::load_task_preset(preset_path);
  sim::Task task;
  if (!sim::parse_task(task_name, &task))
    throw std::invalid_argument("unknown task '" + task_name + "' (expected goal, buttons or push)");
  return sim::default_task_params(task);
}

}  // namespace ir2l::apps

int main(int argc, char** argv) {
  CLI::App app{"ir2l " IR2L_VERSION " (" IR2L_GIT_REVISION
               "): instinct-regulated reinforcement learning at batch scale"};
  app.require_subcommand(1);
  app.option_defaults()->always_capture_default();  // every --help shows each option's default
  // the vector ISA the build targets: FP32 results are bit-identical between builds of the same one
  app.set_version_flag("--version",
                       std::string("ir2l " IR2L_VERSION " " IR2L_GIT_REVISION " ") + ir2l::kernels::simd::kIsa);
  ir2l::apps::add_replay_command(app);
  ir2l::apps::add_rollout_command(app);
  ir2l::apps::add_train_command(app);
  ir2l::apps::add_pipeline_command(app);
  ir2l::apps::add_eval_command(app);
  ir2l::apps::add_bench_command(app);
  ir2l::apps::add_sweep_command(app);
  ir2l::apps::add_checkpoint_command(app);
  app.footer(ir2l::apps::kExitCodes);
  for (CLI::App* sub : app.get_subcommands({})) {
    const std::string f = sub->get_footer();
    sub->footer(f.empty() ? std::string(ir2l::apps::kExitCodes) : f + "\n\n" + ir2l::apps::kExitCodes);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // one line naming the problem, exit 2
    std::cerr << "ir2l: " << e.what() << " (see ir2l --help)\n";
    return 2;
  }
  return 0;
}
