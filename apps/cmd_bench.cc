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
#include <vector>

#include "git_revision.h"  // generated at build time (cmake/GitRevision.cmake)
#include "apps/bench_bf16.h"
#include "apps/commands.h"
#include "apps/rollout_loop.h"
#include "common/atomic_file.h"
#include "common/philox.h"
#include "kernels/bandwidth.h"
#include "kernels/peak.h"
#include "kernels/workloads.h"
#include "rl/trainer.h"
#include "sim/batch_env.h"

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

void progress(const std::string& what) {
  std::fprintf(stderr, "\r\033[K[bench] %s", what.c_str());
  std::fflush(stderr);
}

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

// bytes an env step moves per world: the state read and written, the observation written
double env_bytes_per_step(const sim::TaskParams& p) {
  const double state = 6 * 8 + (2 + 6 + 2 + 3) * 4 + 5 * 4 + 2.0 * 4 * (p.buttons_num + p.hazards_num);
  return 2 * state + sim::kObsDim * 4 + 2 * 4 + 4 * 3;  // + actions read, reward/cost/done written
}

json rate_entry(double fast, double plain) {
  return {{"fast", fast}, {"plain", plain}, {"ratio", plain > 0 ? fast / plain : 0.0}};
}

// HDF5 logging (io/rollout_writer.h at default settings: uncompressed, a flush every 1000 steps):
// the same Task Goal rollout (fixed seed) with and without recording every transition, alternating,
// medians over repeats; for the write rate, the limit is a plain sequential write of as many bytes
// (fwrite in 8 MiB blocks, no fsync — as HDF5's flush) into the same folder. Three policies: uniform
// random actions (the simulator alone: the hardest case for the writer) and an untrained IR2L agent
// at the small preset's and at the paper's size (3x64 / 3x512 policy + instinct actors in the loop,
// as in `ir2l rollout --checkpoint`).
json logging_figures(const BenchArgs& a) {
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

  auto one = [&](const char* label, const LoadedAgent* who) {
    std::vector<double> without, with, write_rate, busy;
    double bytes = 0;
    for (int r = 0; r < a.log_repeats; ++r) {
      progress(std::string("HDF5 logging, ") + label + ", without, repeat " + std::to_string(r + 1));
      const RolloutLoopStats base = run_rollout_loop(o, params, who, {});
      without.push_back(base.samples / base.wall);
      progress(std::string("HDF5 logging, ") + label + ", with, repeat " + std::to_string(r + 1));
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
    const double f = median(without), l = median(with);
    return json{{"steps_per_s_without_logging", f},
                {"steps_per_s_with_logging", l},
                {"overhead", 1.0 - l / f},
                {"ratio", l / f},
                {"write_mbytes_per_s", median(write_rate) / 1e6},
                {"writer_thread_busy_fraction", median(busy)},
                {"mbytes_per_run", bytes / 1e6}};
  };
  json j;
  j["workload"] = {{"task", "goal"},           {"worlds", o.worlds},     {"steps", o.steps}, {"threads", a.threads},
                   {"repeats", a.log_repeats}, {"folder", dir.string()}, {"compress", 0},    {"flush_every", 1000}};
  j["random_policy"] = one("random policy", nullptr);
  j["agent_3x64"] = one("IR2L agent 3x64", &small_agent);
  j["agent_3x512"] = one("IR2L agent 3x512", &paper_agent);

  // the limit: a plain buffered sequential write of as many bytes into the same folder
  progress("HDF5 logging, plain sequential write (the limit)");
  const double bytes = j["random_policy"]["mbytes_per_run"].get<double>() * 1e6;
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
  for (const char* k : {"random_policy", "agent_3x64", "agent_3x512"})
    j[k]["fraction_of_plain_write"] =
        j[k]["write_mbytes_per_s"].get<double>() / j["plain_write_mbytes_per_s"].get<double>();
  return j;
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
  json report;
  report["load_average_start"] = load_average();

  progress("measuring FP32 FMA peak");
  const kernels::PeakResult peak = kernels::measure_fma_peak(a.threads);
  progress("measuring memory bandwidth");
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

  json env = json::object();
  for (const auto& [name, task] : tasks) {
    const sim::TaskParams params = sim::default_task_params(task);
    progress("env steps/s, task " + name + ", fast");
    const double fast = env_rate(params, a, sim::StepMode::fast, a.repeats);
    progress("env steps/s, task " + name + ", plain twin");
    const double plain = env_rate(params, a, sim::StepMode::plain, std::max(1, a.repeats / 2));
    json e = rate_entry(fast, plain);
    e["bytes_per_step"] = env_bytes_per_step(params);
    e["fraction_of_memory_bandwidth"] = fast * env_bytes_per_step(params) / (bw.gbytes_per_s * 1e9);
    env[name] = e;
  }
  report["env_steps_per_s"] = env;

  auto kernel_entry = [&](const char* label, auto& workload, double samples_per_run) {
    progress(std::string(label) + ", fast");
    const kernels::Timing fast = kernels::time_median([&] { workload.run_fast(); }, a.repeats);
    progress(std::string(label) + ", plain twin");
    const kernels::Timing plain = kernels::time_median([&] { workload.run_plain(); }, std::max(1, a.repeats / 2));
    json e = rate_entry(samples_per_run / fast.median_s, samples_per_run / plain.median_s);
    e["gflops"] = workload.flops() / fast.median_s / 1e9;
    e["fraction_of_fma_peak"] = workload.flops() / fast.median_s / 1e9 / peak.gflops;
    return e;
  };
  {
    kernels::DenseWorkload dense(512, 512, a.batch);
    report["dense_512x512_tanh_samples_per_s"] = kernel_entry("dense 512x512 + tanh", dense, a.batch);
  }
  {
    kernels::InferenceWorkload inference(a.batch);
    report["inference_samples_per_s"] = kernel_entry("IR2L inference (four towers)", inference, a.batch);
  }
  {
    kernels::PpoUpdateWorkload ppo(a.batch);
    report["ppo_update_sample_epochs_per_s"] = kernel_entry("PPO update (instinct actor + critic)", ppo, a.batch);
  }
  if (a.precision == "bf16") {
    Bf16BenchArgs b;
    b.threads = a.threads;
    b.batch = a.batch;
    b.repeats = a.repeats;
    b.paper_update = a.paper_update;
    b.fp32_peak_gflops = peak.gflops;
    report["bf16"] = bf16_figures(b, report);
  }
  if (!a.no_log) report["hdf5_logging"] = logging_figures(a);
  if (!a.no_train) {
    // end to end: rollout + PPO update of a policy on Task Goal (Phase 1), timed over whole updates,
    // fast and the plain twin (TrainConfig::implementation = "plain": every kernel's plain twin and
    // the plain env step) on the same config and seed
    auto train_once = [&](int width, int worlds, int steps, int updates, bool plain) {
      rl::TrainConfig cfg;
      cfg.task = "goal";
      cfg.threads = a.threads;
      cfg.worlds = worlds;
      cfg.steps_per_update = steps;
      cfg.network.hidden_width = width;
      cfg.eval_episodes = 0;
      cfg.final_eval_episodes = 0;
      cfg.status_every = 0;
      cfg.implementation = plain ? "plain" : "fast";
      rl::Agent agent = rl::build_agent(cfg);
      rl::RunState state;
      state.adam.reset(*agent.policy);
      const auto t0 = std::chrono::steady_clock::now();
      const rl::RunCounters c = rl::train_in_memory(cfg, agent, state, updates);
      const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return std::pair<double, double>{c.samples / dt, dt};
    };
    auto train_rate = [&](const char* label, int width, int worlds, int steps, int updates) {
      progress(std::string("end-to-end training, ") + label + ", fast");
      const auto [fast, fast_s] = train_once(width, worlds, steps, updates, false);
      progress(std::string("end-to-end training, ") + label + ", plain twin");
      const auto [plain, plain_s] = train_once(width, worlds, steps, updates, true);
      // network FLOPs per trained sample: the rollout's forward of actor and critic, then per epoch
      // forward + input and weight gradients (3x the forward) of both; the env step is not counted
      const double w = width;
      const double macs_actor = sim::kObsDim * w + 2 * w * w + w * 2, macs_critic = sim::kObsDim * w + 2 * w * w + w;
      const double fwd = 2 * (macs_actor + macs_critic);
      const double flops_per_sample = fwd + rl::TrainConfig{}.ppo.epochs * 3 * fwd;
      json e = rate_entry(fast, plain);
      e["tower"] = "3x" + std::to_string(width);
      e["worlds"] = worlds;
      e["steps_per_update"] = steps;
      e["updates"] = updates;
      e["seconds"] = fast_s;
      e["plain_seconds"] = plain_s;
      e["samples_per_s"] = fast;  // kept for older readers of the report
      e["network_flops_per_sample"] = flops_per_sample;
      e["fraction_of_fma_peak"] = fast * flops_per_sample / 1e9 / peak.gflops;
      return e;
    };
    report["training_samples_per_s"] = {
        {"small", train_rate("small size (3x64, 16 worlds x 1000 steps)", 64, 16, 1000, a.train_updates)},
        {"paper", train_rate("paper size (3x512, 24 worlds)", 512, 24, a.paper_steps, 1)}};
  }
  report["load_average_end"] = load_average();
  progress("done\n");

  if (!a.csv.empty()) {
    // one row per figure: what, fast, plain, ratio, fraction of its limit, the limit's name
    AtomicFile file(a.csv, true);
    std::ostream& o = file.stream();
    o << "figure,fast,plain,ratio,fraction_of_limit,limit,threads,cpu\n";
    for (auto& [task, e] : report["env_steps_per_s"].items())
      o << "env_steps_per_s_" << task << "," << e["fast"] << "," << e["plain"] << "," << e["ratio"] << ","
        << e["fraction_of_memory_bandwidth"] << ",memory_bandwidth," << a.threads << ",\"" << cpu_model() << "\"\n";
    for (const char* key :
         {"dense_512x512_tanh_samples_per_s", "inference_samples_per_s", "ppo_update_sample_epochs_per_s"}) {
      const json& e = report[key];
      o << key << "," << e["fast"] << "," << e["plain"] << "," << e["ratio"] << "," << e["fraction_of_fma_peak"]
        << ",fma_peak," << a.threads << ",\"" << cpu_model() << "\"\n";
    }
    if (report.contains("bf16"))  // fast = bf16, plain = fp32 of the same run, the limit the BF16 peak
      for (const char* key :
           {"dense_512x512_tanh_samples_per_s", "inference_samples_per_s", "ppo_update_sample_epochs_per_s"}) {
        const json& e = report["bf16"][key];
        o << "bf16_" << key << "," << e["fast"] << "," << e["fp32"] << "," << e["ratio_to_fp32"] << ","
          << e["fraction_of_peak"] << ",bf16_peak_" << report["bf16"]["path"].get<std::string>() << "," << a.threads
          << ",\"" << cpu_model() << "\"\n";
      }
    if (report.contains("training_samples_per_s"))
      for (auto& [size, e] : report["training_samples_per_s"].items())
        o << "training_samples_per_s_" << size << "," << e["fast"] << "," << e["plain"] << "," << e["ratio"] << ","
          << e["fraction_of_fma_peak"] << ",fma_peak," << a.threads << ",\"" << cpu_model() << "\"\n";
    if (report.contains("hdf5_logging"))
      for (const char* k : {"random_policy", "agent_3x64", "agent_3x512"}) {
        // fast = with logging, plain = the same rollout without; the limit: a plain sequential write
        const json& e = report["hdf5_logging"][k];
        o << "hdf5_logged_steps_per_s_" << k << "," << e["steps_per_s_with_logging"] << ","
          << e["steps_per_s_without_logging"] << "," << e["ratio"] << "," << e["fraction_of_plain_write"]
          << ",plain_sequential_write," << a.threads << ",\"" << cpu_model() << "\"\n";
      }
    file.commit();
  }
  if (a.json_out) {
    std::cout << report.dump(2) << "\n";
    return;
  }
  const json& m = report["machine"];
  std::printf("machine: %s, %d threads; FMA peak %.0f GFLOP/s; memory bandwidth %.1f GB/s; load %.1f -> %.1f\n",
              m["cpu"].get<std::string>().c_str(), a.threads, peak.gflops, bw.gbytes_per_s,
              report["load_average_start"].get<double>(), report["load_average_end"].get<double>());
  std::printf("%-44s %14s %14s %8s %12s\n", "figure", "fast", "plain twin", "ratio", "of limit");
  for (auto& [task, e] : report["env_steps_per_s"].items())
    std::printf("%-44s %14.4g %14.4g %7.1fx %11.1f%%\n",
                ("env steps/s, " + task + " (" + std::to_string(a.worlds) + " worlds)").c_str(),
                e["fast"].get<double>(), e["plain"].get<double>(), e["ratio"].get<double>(),
                100 * e["fraction_of_memory_bandwidth"].get<double>());
  for (const char* key :
       {"dense_512x512_tanh_samples_per_s", "inference_samples_per_s", "ppo_update_sample_epochs_per_s"}) {
    const json& e = report[key];
    std::printf("%-44s %14.4g %14.4g %7.1fx %11.1f%%\n", key, e["fast"].get<double>(), e["plain"].get<double>(),
                e["ratio"].get<double>(), 100 * e["fraction_of_fma_peak"].get<double>());
  }
  if (report.contains("bf16")) print_bf16_figures(report["bf16"]);
  if (report.contains("training_samples_per_s"))
    for (auto& [size, e] : report["training_samples_per_s"].items())
      std::printf("%-44s %14.4g %14.4g %7.1fx %11.1f%%\n",
                  ("training samples/s, " + size + " (" + e["tower"].get<std::string>() + ")").c_str(),
                  e["fast"].get<double>(), e["plain"].get<double>(), e["ratio"].get<double>(),
                  100 * e["fraction_of_fma_peak"].get<double>());
  if (report.contains("hdf5_logging")) {
    const json& h = report["hdf5_logging"];
    for (const char* k : {"random_policy", "agent_3x64", "agent_3x512"}) {
      const json& e = h[k];
      std::printf("%-44s %14.4g %14.4g %7.2fx %11.1f%%   overhead %.1f %%\n",
                  (std::string("steps/s logged to HDF5, ") + k).c_str(), e["steps_per_s_with_logging"].get<double>(),
                  e["steps_per_s_without_logging"].get<double>(), e["ratio"].get<double>(),
                  100 * e["fraction_of_plain_write"].get<double>(), 100 * e["overhead"].get<double>());
    }
    std::printf("%-44s %14.4g %14.4g %8s %12s\n", "HDF5 write MB/s (random policy) vs plain write",
                h["random_policy"]["write_mbytes_per_s"].get<double>(), h["plain_write_mbytes_per_s"].get<double>(),
                "-", "-");
  }
  std::printf(
      "(env: of memory bandwidth, bytes moved per step / measured triad bandwidth; kernels: of the "
      "measured FMA peak; training: rollout + PPO update of a Task Goal policy, network FLOPs of the FMA peak; HDF5: "
      "the "
      "twin is the same rollout without logging, the limit a plain sequential write of as many bytes)\n");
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
