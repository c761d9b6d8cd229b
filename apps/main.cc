// ir2l: instinct-regulated RL at batch scale. Subcommands in apps/cmd_*.cc.
#include <cstdlib>
#include <iostream>

#include "git_revision.h"  // generated at build time (cmake/GitRevision.cmake)
#include "apps/commands.h"
#include "sim/task_preset.h"

namespace ir2l::apps {

void run_command(const std::string& name, const std::function<void()>& body) {
  try {
    body();
  } catch (const std::exception& e) {
    std::cerr << "ir2l " << name << ": " << e.what() << "\n";
    std::exit(2);
  }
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
  app.set_version_flag("--version", "ir2l " IR2L_VERSION " " IR2L_GIT_REVISION);
  ir2l::apps::add_replay_command(app);
  ir2l::apps::add_rollout_command(app);
  ir2l::apps::add_train_command(app);
  ir2l::apps::add_pipeline_command(app);
  ir2l::apps::add_eval_command(app);
  ir2l::apps::add_bench_command(app);
  ir2l::apps::add_sweep_command(app);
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
