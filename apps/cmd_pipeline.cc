// ir2l pipeline: the whole experiment of a preset (rl/pipeline.h); writes DIR/summary.json.
#include <memory>

#include "apps/commands.h"
#include "rl/pipeline.h"

namespace ir2l::apps {

void add_pipeline_command(CLI::App& app) {
  auto opt = std::make_shared<rl::PipelineOptions>();
  CLI::App* cmd = app.add_subcommand(
      "pipeline", "Run the whole experiment of a preset: Phase 1, Phase 2, the pre-trained baseline's pretraining, "
                  "then IR2L, random and pre-trained transfer to Buttons and Push; writes DIR/summary.json");
  cmd->add_option("--preset", opt->preset, "Preset name (data/experiments/NAME.toml: paper, small, tiny) or file")->required();
  cmd->add_option("--out", opt->out_dir, "Output folder (one run folder per stage, method, target and seed)")->required();
  cmd->add_flag("--overwrite", opt->overwrite, "Replace an existing pipeline folder");
  cmd->add_flag("--resume", opt->resume, "Continue an interrupted pipeline: finished runs are reused, others resumed");
  cmd->callback([opt] {
    opt->git_revision = IR2L_GIT_REVISION;
    run_command("pipeline", [&] { rl::run_pipeline(*opt); });
  });
}

}  // namespace ir2l::apps
