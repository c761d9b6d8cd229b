#include "apps/bench_logging.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <vector>

#include "git_revision.h"  // generated at build time (cmake/GitRevision.cmake)
#include "apps/rollout_loop.h"
#include "io/rollout_writer.h"
#include "rl/trainer.h"
#include "sim/task_params.h"

namespace ir2l::apps {

// HDF5 logging (io/rollout_writer.h at default settings: uncompressed, a flush every 1000 steps):
// the same Task Goal rollout (fixed seed) with and without recording every transition, alternating,
// medians over repeats; for the write rate, the limit is a plain sequential write of as many bytes
// (fwrite in 8 MiB blocks, no fsync — as HDF5's flush) into the same folder. Three policies: uniform
// random actions (the simulator alone: the hardest case for the writer) and an untrained IR2L agent
// at the small preset's and at the paper's size (3x64 / 3x512 policy + instinct actors in the loop,
// as in `ir2l rollout --checkpoint`).
void add_logging_figures(const LoggingBenchArgs& a, BenchReport& report) {
  namespace fs = std::filesystem;
  const fs::path dir = a.dir.empty() ? fs::temp_directory_path() : fs::path(a.dir);
  const std::string stem = (dir / ("ir2l_bench_" + std::to_string(::getpid()))).string();
  const sim::TaskParams params = sim::default_task_params(sim::Task::goal);
  RolloutLoopOptions o;
  o.worlds = a.worlds;
  o.steps = a.steps;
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
    for (int r = 0; r < a.repeats; ++r) {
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
    const double f = median_of(without), l = median_of(with);
    Figure e =
        make_figure(FigureGroup::logging, std::string("hdf5_logged_steps_per_s_") + key, {"hdf5_logging", key}, l, f, 0,
                    "plain_sequential_write", "fraction_of_plain_write", std::string("steps/s logged to HDF5, ") + key);
    e.ratio = l / f;
    e.fast_name = "steps_per_s_with_logging";
    e.plain_name = "steps_per_s_without_logging";
    e.extra = {{"overhead", 1.0 - l / f},
               {"write_mbytes_per_s", median_of(write_rate) / 1e6},
               {"writer_thread_busy_fraction", median_of(busy)},
               {"mbytes_per_run", bytes / 1e6}};
    e.ratio_digits = 2;
    char suffix[64];
    std::snprintf(suffix, sizeof suffix, "   overhead %.1f %%", 100 * (1.0 - l / f));
    e.text_suffix = suffix;
    return e;
  };
  nlohmann::json& j = report.meta["hdf5_logging"];
  j["workload"] = {{"task", "goal"},       {"worlds", o.worlds},     {"steps", o.steps}, {"threads", a.threads},
                   {"repeats", a.repeats}, {"folder", dir.string()}, {"compress", 0},    {"flush_every", 1000}};
  std::vector<Figure> figures = {one("random_policy", "random policy", nullptr),
                                 one("agent_3x64", "IR2L agent 3x64", &small_agent),
                                 one("agent_3x512", "IR2L agent 3x512", &paper_agent)};

  // the limit: a plain buffered sequential write of as many bytes into the same folder
  bench_progress("HDF5 logging, plain sequential write (the limit)");
  const double bytes = figures[0].extra["mbytes_per_run"].get<double>() * 1e6;
  std::vector<char> block(8u << 20, 1);
  std::vector<double> raw;
  for (int r = 0; r < a.repeats; ++r) {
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
  j["plain_write_mbytes_per_s"] = median_of(raw) / 1e6;
  for (Figure& f : figures) {
    f.fraction = f.extra["write_mbytes_per_s"].get<double>() / j["plain_write_mbytes_per_s"].get<double>();
    report.add(std::move(f));
  }
}

}  // namespace ir2l::apps
