// ir2l bench: how fast each part runs on this machine, beside its plain twin and the machine's limit
// (measured FP32 FMA peak, measured memory bandwidth). Medians over repeats, one run.
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "apps/bench_bf16.h"
#include "apps/bench_env.h"
#include "apps/bench_logging.h"
#include "apps/bench_report.h"
#include "apps/bench_training.h"
#include "apps/commands.h"
#include "common/atomic_file.h"
#include "kernels/bandwidth.h"
#include "kernels/peak.h"
#include "kernels/workloads.h"
#include "rl/trainer.h"
#include "sim/task_params.h"

namespace ir2l::apps {
namespace {

using nlohmann::json;

struct BenchArgs {
  bool json_out = false;
  std::string csv;
  int threads = 2, worlds = 16384, env_steps = 1000, batch = 4096, repeats = 5;
  double bandwidth_mib = 256;
  int train_updates = 2, paper_steps = 250;
  bool no_train = false;
  std::string tasks = "goal,buttons,push";
  // HDF5 logging: a Task Goal rollout with and without RolloutWriter, files in log_dir
  int log_worlds = 2048, log_steps = 200, log_repeats = 3;
  std::string log_dir;  // empty: the system's temporary folder
  bool no_log = false;
  std::string precision = "fp32";  // bf16: also the BF16 figures beside FP32's
  bool paper_update = false;
};

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

double load_average() {
  std::ifstream in("/proc/loadavg");
  double v = -1;
  in >> v;
  return v;
}

void run_bench(const BenchArgs& a) {
  if (a.threads <= 0 || a.worlds <= 0 || a.env_steps <= 0 || a.batch <= 0 || a.repeats <= 0 || !(a.bandwidth_mib > 0))
    throw std::invalid_argument("--threads, --worlds, --env-steps, --batch, --repeats and --bandwidth-mib must be > 0");
  if (a.log_worlds <= 0 || a.log_steps <= 0 || a.log_repeats <= 0)
    throw std::invalid_argument("--log-worlds, --log-steps and --log-repeats must be > 0");
  std::vector<std::pair<std::string, sim::Task>> tasks;
  std::string list = a.tasks + ",";
  for (size_t pos; (pos = list.find(',')) != std::string::npos; list.erase(0, pos + 1)) {
    const std::string name = list.substr(0, pos);
    if (name.empty()) continue;
    sim::Task task;
    if (!sim::parse_task(name, &task)) throw std::invalid_argument("--tasks: unknown task '" + name + "'");
    tasks.emplace_back(name, task);
  }
  omp_set_num_threads(a.threads);
  BenchReport r;
  json& report = r.meta;
  report["load_average_start"] = load_average();

  bench_progress("measuring FP32 FMA peak");
  const kernels::PeakResult peak = kernels::measure_fma_peak(a.threads);
  bench_progress("measuring memory bandwidth");
  const kernels::BandwidthResult bw = kernels::measure_memory_bandwidth(a.threads, a.bandwidth_mib);
  report["machine"] = {{"cpu", cpu_model()},
                       {"hardware_threads", std::thread::hardware_concurrency()},
                       {"threads", a.threads},
                       {"fma_peak_gflops", peak.gflops},
                       {"fma_peak_gflops_per_thread", peak.gflops_per_thread},
                       {"memory_bandwidth_gbytes_per_s", bw.gbytes_per_s},
                       {"fma_peak_gflops_range", {peak.lowest_gflops, peak.highest_gflops}},
                       {"memory_bandwidth_gbytes_per_s_range", {bw.lowest_gbytes_per_s, bw.highest_gbytes_per_s}}};
  report["warnings"] = json::array();
  for (const std::string& w :
       {kernels::probe_disagreement("FMA peak", peak.lowest_gflops, peak.highest_gflops, "GFLOP/s"),
        kernels::probe_disagreement("memory bandwidth", bw.lowest_gbytes_per_s, bw.highest_gbytes_per_s, "GB/s")})
    if (!w.empty()) report["warnings"].push_back(w);
  report["workload"] = {{"env_worlds", a.worlds},
                        {"env_steps_per_repeat", a.env_steps},
                        {"inference_batch", a.batch},
                        {"ppo_minibatch", a.batch},
                        {"repeats", a.repeats},
                        {"inference_towers",
                         "policy actor 92-512-512-512-2, policy critic 92-...-1, "
                         "instinct actor 94-...-3, instinct critic 94-...-1 (Tanh)"},
                        {"ppo_update",
                         "instinct actor + log-std and critic: forward, PPO loss, backward, "
                         "grad-norm clip, Adam"}};

  add_env_figures({.threads = a.threads,
                   .worlds = a.worlds,
                   .env_steps = a.env_steps,
                   .repeats = a.repeats,
                   .bandwidth_gbytes_per_s = bw.gbytes_per_s},
                  tasks, r);

  auto kernel_entry = [&](const char* key, const char* label, auto& workload, double samples_per_run) {
    bench_progress(std::string(label) + ", fast");
    const kernels::Timing fast = kernels::time_median([&] { workload.run_fast(); }, a.repeats);
    bench_progress(std::string(label) + ", plain twin");
    const kernels::Timing plain = kernels::time_median([&] { workload.run_plain(); }, std::max(1, a.repeats / 2));
    const double gflops = workload.flops() / fast.median_s / 1e9;
    Figure e =
        make_figure(FigureGroup::kernel, key, {key}, samples_per_run / fast.median_s, samples_per_run / plain.median_s,
                    gflops / peak.gflops, "fma_peak", "fraction_of_fma_peak", key);
    e.extra = {{"gflops", gflops}};
    r.add(std::move(e));
  };
  {
    kernels::DenseWorkload dense(512, 512, a.batch);
    kernel_entry("dense_512x512_tanh_samples_per_s", "dense 512x512 + tanh", dense, a.batch);
  }
  {
    kernels::InferenceWorkload inference(a.batch);
    kernel_entry("inference_samples_per_s", "IR2L inference (four towers)", inference, a.batch);
  }
  {
    kernels::PpoUpdateWorkload ppo(a.batch);
    kernel_entry("ppo_update_sample_epochs_per_s", "PPO update (instinct actor + critic)", ppo, a.batch);
  }
  if (a.precision == "bf16") {
    Bf16BenchArgs b;
    b.threads = a.threads;
    b.batch = a.batch;
    b.repeats = a.repeats;
    b.paper_update = a.paper_update;
    b.fp32_peak_gflops = peak.gflops;
    add_bf16_figures(b, r);
  }
  if (!a.no_log)
    add_logging_figures({.threads = a.threads,
                         .worlds = a.log_worlds,
                         .steps = a.log_steps,
                         .repeats = a.log_repeats,
                         .dir = a.log_dir},
                        r);
  if (!a.no_train) {
    // end to end: rollout + PPO update of a policy on Task Goal (Phase 1), timed over whole updates,
    // fast and the plain twin (TrainConfig::implementation = "plain": every kernel's plain twin and
    // the plain env step) on the same config and seed
    auto train_once = [&](int width, int worlds, int steps, int updates, bool plain) {
      rl::TrainConfig cfg = bench_train_config(a.threads);
      cfg.worlds = worlds;
      cfg.steps_per_update = steps;
      cfg.network.hidden_width = width;
      cfg.implementation = plain ? "plain" : "fast";
      const TimedTraining t = time_training(cfg, updates);
      return std::tuple<double, double, double>{t.samples / t.seconds, t.seconds, t.forward_flops_per_sample};
    };
    auto train_rate = [&](const char* size, const char* label, int width, int worlds, int steps, int updates) {
      bench_progress(std::string("end-to-end training, ") + label + ", fast");
      const auto [fast, fast_s, fwd] = train_once(width, worlds, steps, updates, false);
      bench_progress(std::string("end-to-end training, ") + label + ", plain twin");
      [[maybe_unused]] const auto [plain, plain_s, plain_fwd] = train_once(width, worlds, steps, updates, true);
      // network FLOPs per trained sample: the rollout's forward of actor and critic, then per epoch
      // forward + input and weight gradients (3x the forward) of both; the env step is not counted
      const double flops_per_sample = fwd + rl::TrainConfig{}.ppo.epochs * 3 * fwd;
      const std::string tower = "3x" + std::to_string(width);
      Figure e = make_figure(FigureGroup::training, std::string("training_samples_per_s_") + size,
                             {"training_samples_per_s", size}, fast, plain, fast * flops_per_sample / 1e9 / peak.gflops,
                             "fma_peak", "fraction_of_fma_peak",
                             std::string("training samples/s, ") + size + " (" + tower + ")");
      e.extra = {{"tower", tower},
                 {"worlds", worlds},
                 {"steps_per_update", steps},
                 {"updates", updates},
                 {"seconds", fast_s},
                 {"plain_seconds", plain_s},
                 {"samples_per_s", fast},  // kept for older readers of the report
                 {"network_flops_per_sample", flops_per_sample}};
      r.add(std::move(e));
    };
    train_rate("small", "small size (3x64, 16 worlds x 1000 steps)", 64, 16, 1000, a.train_updates);
    train_rate("paper", "paper size (3x512, 24 worlds)", 512, 24, a.paper_steps, 1);
  }
  report["load_average_end"] = load_average();
  bench_progress("done\n");
  if (a.json_out)  // the table prints them under its machine line
    for (const json& w : report["warnings"])
      std::fprintf(stderr, "ir2l bench: warning: %s\n", w.get<std::string>().c_str());

  if (!a.csv.empty()) {
    AtomicFile file(a.csv, true);
    render_csv(r, file.stream());
    file.commit();
  }
  if (a.json_out)
    std::cout << render_json(r).dump(2) << "\n";
  else
    render_text(r);
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* cmd =
      app.add_subcommand("bench", "Throughput of the simulator and the kernels beside their twins and limits");
  cmd->add_flag("--json", args->json_out, "Print one JSON object instead of the table");
  cmd->add_option("--csv", args->csv, "Also write the figures as CSV to this file (replaced)");
  cmd->add_option("--threads", args->threads, "OpenMP threads")->capture_default_str();
  cmd->add_option("--worlds", args->worlds, "Worlds per env benchmark")->capture_default_str();
  cmd->add_option("--env-steps", args->env_steps,
                  "Env steps timed per repeat: steps 10 .. 10+N of an episode, every repeat from the same reset")
      ->capture_default_str();
  cmd->add_option("--batch", args->batch, "Inference batch and PPO minibatch")->capture_default_str();
  cmd->add_option("--repeats", args->repeats, "Timed repeats per figure (median reported)")->capture_default_str();
  cmd->add_option("--bandwidth-mib", args->bandwidth_mib, "Array size of the bandwidth triad (MiB each)")
      ->capture_default_str();
  cmd->add_option("--train-updates", args->train_updates, "Updates timed for the small end-to-end figure")
      ->capture_default_str();
  cmd->add_option("--paper-steps", args->paper_steps,
                  "Steps per world of the one paper-size update timed (24 worlds, 3x512)")
      ->capture_default_str();
  cmd->add_flag("--no-train", args->no_train, "Skip the end-to-end training figures");
  cmd->add_option("--tasks", args->tasks, "Comma-separated tasks for the env figures")->capture_default_str();
  cmd->add_option("--log-worlds", args->log_worlds, "Worlds of the HDF5 logging rollout (Task Goal)")
      ->capture_default_str();
  cmd->add_option("--log-steps", args->log_steps, "Steps of the HDF5 logging rollout")->capture_default_str();
  cmd->add_option("--log-repeats", args->log_repeats, "Repeats of the HDF5 logging figures (median reported)")
      ->capture_default_str();
  cmd->add_option("--log-dir", args->log_dir, "Folder for the HDF5 logging files (default: the temporary folder)");
  cmd->add_flag("--no-log", args->no_log, "Skip the HDF5 logging figures");
  cmd->add_option("--precision", args->precision,
                  "bf16: also time the towers with BF16 GEMMs (the fastest unit this CPU has; IR2L_BF16_PATH "
                  "picks another) beside the FP32 figures of the same run, against the unit's measured peak")
      ->check(CLI::IsMember({"fp32", "bf16"}))
      ->capture_default_str();
  cmd->add_flag("--paper-update", args->paper_update,
                "With --precision bf16: time one whole paper-scale update (216,000 samples, 3x512) in fp32 with "
                "the paper layout and in bf16 with the wide layout (about a minute each on 2 slow cores)");
  cmd->callback([args] { run_command("bench", [&] { run_bench(*args); }); });
}

}  // namespace ir2l::apps
