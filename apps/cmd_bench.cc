// ir2l bench: how fast each part runs on this machine, beside its plain twin and the machine's limit
// (measured FP32 FMA peak, measured memory bandwidth). Medians over repeats, one run.
#include <omp.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "git_revision.h"  // generated at build time (cmake/GitRevision.cmake)
#include "apps/bench_bf16.h"
#include "apps/bench_report.h"
#include "apps/bench_training.h"
#include "apps/commands.h"
#include "apps/rollout_loop.h"
#include "common/atomic_file.h"
#include "common/philox.h"
#include "kernels/bandwidth.h"
#include "kernels/peak.h"
#include "kernels/workloads.h"
#include "rl/trainer.h"
#include "sim/batch_env.h"
#include "sim/world_fields.h"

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

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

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

// env steps/s of one task, fast or plain: the median over repeats of steps [10, 10 + env_steps) of
// an episode; every repeat starts from the same fresh reset and the same actions, so each repeat,
// fast or plain, steps exactly the same worlds through the same window (the work grows as the
// robots reach boxes and buttons later in an episode, so different windows would not compare)
double env_rate(const sim::TaskParams& params, const BenchArgs& a, sim::StepMode mode, int repeats) {
  constexpr int kWarmup = 10;
  sim::BatchEnv env(params, a.worlds, 1, {a.threads, mode});
  const auto stride = static_cast<size_t>(env.stride());
  AlignedVector<float> obs(sim::kObsDim * stride), reward(stride), cost(stride);
  std::vector<uint8_t> done(stride);
  const int total = kWarmup + a.env_steps;
  std::vector<AlignedVector<float>> actions(static_cast<size_t>(total), AlignedVector<float>(2 * stride, 0.0f));
  for (int t = 0; t < total; ++t)
    for (int w = 0; w < a.worlds; ++w) {
      const auto b = CounterRng(1, static_cast<uint32_t>(w), static_cast<uint32_t>(t), kStreamActions).block(0);
      actions[static_cast<size_t>(t)][static_cast<size_t>(w)] = uniform01(b.v[0]) * 2 - 1;
      actions[static_cast<size_t>(t)][stride + static_cast<size_t>(w)] = uniform01(b.v[1]) * 2 - 1;
    }
  const sim::StepOutput out{obs.data(), reward.data(), cost.data(), done.data(), nullptr, nullptr};
  std::vector<double> rates;
  for (int r = 0; r < repeats; ++r) {
    env.reset(obs.data());  // episode 0 of every world again: the same layouts
    for (int t = 0; t < kWarmup; ++t) env.step(actions[static_cast<size_t>(t)].data(), out);
    const auto t0 = std::chrono::steady_clock::now();
    for (int t = kWarmup; t < total; ++t) env.step(actions[static_cast<size_t>(t)].data(), out);
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rates.push_back(static_cast<double>(a.worlds) * a.env_steps / dt);
  }
  return median(rates);
}

// elements per world of a WorldState field that every env step streams: one of a per-step field, one
// per object of the task of a button / hazard field, none of an event field (read only by the rare
// per-world events: episode start, goal re-spawn)
double streamed_per_world(sim::FieldKind kind, const sim::TaskParams& p) {
  switch (kind) {
    case sim::FieldKind::step:
      return 1;
    case sim::FieldKind::event:
      return 0;
    case sim::FieldKind::button:
      return p.buttons_num;
    case sim::FieldKind::hazard:
      return p.hazards_num;
  }
  return 0;
}

// bytes an env step moves per world, from the world state's field table (sim/world_fields.h) and the
// types of StepOutput: the streamed state read and written (every streamed field counted both ways:
// the table does not say which ones a step only reads), the 2 float actions read, the observation,
// reward, cost and done written. The former hand-written sum (6 doubles, 13 floats, 5 integers,
// 2 floats per object; 4 bytes each for reward, cost, done) counted 19 bytes more per step for
// every task (goal 1076 -> 1057, buttons 820 -> 801, push 964 -> 945): the two event fields
// (episode, rng_draws: 2 x 4 bytes read and written) and done as 4 bytes (it is a uint8_t).
template <class T>
constexpr double bytes_of(T* sim::StepOutput::*) {
  return sizeof(T);  // one element of an output array
}

double env_bytes_per_step(const sim::TaskParams& p) {
  double state = 0;
#define IR2L_BENCH_FIELD_BYTES(T, name, kind, member) \
  state += static_cast<double>(sizeof(T)) * streamed_per_world(sim::FieldKind::kind, p);
  IR2L_WORLD_FIELDS(IR2L_BENCH_FIELD_BYTES)
#undef IR2L_BENCH_FIELD_BYTES
  const double outputs = sim::kObsDim * bytes_of(&sim::StepOutput::obs) + bytes_of(&sim::StepOutput::reward) +
                         bytes_of(&sim::StepOutput::cost) + bytes_of(&sim::StepOutput::done);
  return 2 * state + 2 * sizeof(float) + outputs;  // 2 actions of float (BatchEnv::step)
}

// HDF5 logging (io/rollout_writer.h at default settings: uncompressed, a flush every 1000 steps):
// the same Task Goal rollout (fixed seed) with and without recording every transition, alternating,
// medians over repeats; for the write rate, the limit is a plain sequential write of as many bytes
// (fwrite in 8 MiB blocks, no fsync — as HDF5's flush) into the same folder. Three policies: uniform
// random actions (the simulator alone: the hardest case for the writer) and an untrained IR2L agent
// at the small preset's and at the paper's size (3x64 / 3x512 policy + instinct actors in the loop,
// as in `ir2l rollout --checkpoint`).
void add_logging_figures(const BenchArgs& a, BenchReport& report) {
  namespace fs = std::filesystem;
  const fs::path dir = a.log_dir.empty() ? fs::temp_directory_path() : fs::path(a.log_dir);
  const std::string stem = (dir / ("ir2l_bench_" + std::to_string(::getpid()))).string();
  const sim::TaskParams params = sim::default_task_params(sim::Task::goal);
  RolloutLoopOptions o;
  o.worlds = a.log_worlds;
  o.steps = a.log_steps;
  o.seed = 1;
  o.threads = a.threads;
  auto fresh_agent = [&](int width) {
    LoadedAgent agent;
    agent.cfg.phase = "instinct";  // builds a fresh policy and instinct
    agent.cfg.network.hidden_width = width;
    agent.cfg.threads = a.threads;
    agent.agent = rl::build_agent(agent.cfg);
    return agent;
  };
  const LoadedAgent small_agent = fresh_agent(64), paper_agent = fresh_agent(512);

  auto one = [&](const char* key, const char* label, const LoadedAgent* who) {
    std::vector<double> without, with, write_rate, busy;
    double bytes = 0;
    for (int r = 0; r < a.log_repeats; ++r) {
      bench_progress(std::string("HDF5 logging, ") + label + ", without, repeat " + std::to_string(r + 1));
      const RolloutLoopStats base = run_rollout_loop(o, params, who, {});
      without.push_back(base.samples / base.wall);
      bench_progress(std::string("HDF5 logging, ") + label + ", with, repeat " + std::to_string(r + 1));
      io::RolloutWriterOptions w;
      w.path = stem + ".h5";
      w.overwrite = true;
      w.num_worlds = o.worlds;
      w.stride = (o.worlds + sim::kBlock - 1) / sim::kBlock * sim::kBlock;
      w.episode_length = params.num_steps;
      w.seed = o.seed;
      w.config_json = R"({"command": "bench"})";
      w.git_revision = IR2L_GIT_REVISION;
      double rate = 0;
      {
        io::RolloutWriter writer(w);
        const RolloutLoopStats s = run_rollout_loop(o, params, who, {&writer, nullptr});
        rate = s.samples / s.wall;
        bytes = writer.bytes_written();
        write_rate.push_back(bytes / s.wall);
        busy.push_back(writer.writer_seconds() / s.wall);
      }
      with.push_back(rate);
      std::error_code ec;
      fs::remove(w.path, ec);
    }
    // fast = with logging, plain = the same rollout without; the limit: a plain sequential write
    // (the fraction of it: below, once measured)
    const double f = median(without), l = median(with);
    Figure e =
        make_figure(FigureGroup::logging, std::string("hdf5_logged_steps_per_s_") + key, {"hdf5_logging", key}, l, f, 0,
                    "plain_sequential_write", "fraction_of_plain_write", std::string("steps/s logged to HDF5, ") + key);
    e.ratio = l / f;
    e.fast_name = "steps_per_s_with_logging";
    e.plain_name = "steps_per_s_without_logging";
    e.extra = {{"overhead", 1.0 - l / f},
               {"write_mbytes_per_s", median(write_rate) / 1e6},
               {"writer_thread_busy_fraction", median(busy)},
               {"mbytes_per_run", bytes / 1e6}};
    e.ratio_digits = 2;
    char suffix[64];
    std::snprintf(suffix, sizeof suffix, "   overhead %.1f %%", 100 * (1.0 - l / f));
    e.text_suffix = suffix;
    return e;
  };
  json& j = report.meta["hdf5_logging"];
  j["workload"] = {{"task", "goal"},           {"worlds", o.worlds},     {"steps", o.steps}, {"threads", a.threads},
                   {"repeats", a.log_repeats}, {"folder", dir.string()}, {"compress", 0},    {"flush_every", 1000}};
  std::vector<Figure> figures = {one("random_policy", "random policy", nullptr),
                                 one("agent_3x64", "IR2L agent 3x64", &small_agent),
                                 one("agent_3x512", "IR2L agent 3x512", &paper_agent)};

  // the limit: a plain buffered sequential write of as many bytes into the same folder
  bench_progress("HDF5 logging, plain sequential write (the limit)");
  const double bytes = figures[0].extra["mbytes_per_run"].get<double>() * 1e6;
  std::vector<char> block(8u << 20, 1);
  std::vector<double> raw;
  for (int r = 0; r < a.log_repeats; ++r) {
    const std::string path = stem + ".raw";
    const auto t0 = std::chrono::steady_clock::now();
    {
      std::FILE* fp = std::fopen(path.c_str(), "wb");
      if (!fp) throw std::runtime_error(path + ": cannot write (--log-dir)");
      for (double done = 0; done < bytes; done += static_cast<double>(block.size()))
        if (std::fwrite(block.data(), 1, block.size(), fp) != block.size()) {
          std::fclose(fp);
          throw std::runtime_error(path + ": write failed (disk full?)");
        }
      std::fclose(fp);
    }
    raw.push_back(bytes / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    std::error_code ec;
    fs::remove(path, ec);
  }
  j["plain_write_mbytes_per_s"] = median(raw) / 1e6;
  for (Figure& f : figures) {
    f.fraction = f.extra["write_mbytes_per_s"].get<double>() / j["plain_write_mbytes_per_s"].get<double>();
    report.add(std::move(f));
  }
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
                       {"memory_bandwidth_gbytes_per_s", bw.gbytes_per_s}};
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

  report["env_steps_per_s"] = json::object();  // present with no task too
  for (const auto& [name, task] : tasks) {
    const sim::TaskParams params = sim::default_task_params(task);
    bench_progress("env steps/s, task " + name + ", fast");
    const double fast = env_rate(params, a, sim::StepMode::fast, a.repeats);
    bench_progress("env steps/s, task " + name + ", plain twin");
    const double plain = env_rate(params, a, sim::StepMode::plain, std::max(1, a.repeats / 2));
    const double bytes = env_bytes_per_step(params);
    Figure e = make_figure(FigureGroup::env, "env_steps_per_s_" + name, {"env_steps_per_s", name}, fast, plain,
                           fast * bytes / (bw.gbytes_per_s * 1e9), "memory_bandwidth", "fraction_of_memory_bandwidth",
                           "env steps/s, " + name + " (" + std::to_string(a.worlds) + " worlds)");
    e.extra = {{"bytes_per_step", bytes}};
    r.add(std::move(e));
  }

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
  if (!a.no_log) add_logging_figures(a, r);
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
