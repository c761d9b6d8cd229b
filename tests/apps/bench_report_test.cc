// ir2l bench's three renderers of one table of figures: the JSON report's keys, the CSV's header,
// rows and limits and the text table's line labels are the layout other tools read (they must not
// drift), the CSV carries the JSON's numbers, and the derived bytes per env step and network FLOPs
// per trained sample equal their sums written out by hand.
#include <algorithm>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "rl/train_config.h"
#include "sim/observation_layout.h"
#include "sim/task_params.h"
#include "tests/apps/recording_test_util.h"

namespace {

using nlohmann::json;

class BenchReport : public ir2l::apps::testing::RecordingTest {
 protected:
  // ir2l bench at tiny sizes; stdout
  std::string bench(const std::string& args) const {
    const ir2l::apps::testing::RunResult r = ir2l(
        "bench --threads 1 --tasks goal,buttons,push --worlds 32 --env-steps 2 --batch 32 --repeats 1 "
        "--bandwidth-mib 8 " +
        args);
    EXPECT_EQ(r.code, 0) << r.err;
    return r.out;
  }
  static std::set<std::string> keys(const json& j) {
    std::set<std::string> out;
    for (const auto& [k, v] : j.items()) out.insert(k);
    return out;
  }
};

TEST_F(BenchReport, JsonAndCsvKeepTheirLayout) {
  const std::string csv = path("figures.csv");
  const json j =
      json::parse(bench("--json --precision bf16 --train-updates 1 --paper-steps 4 --log-worlds 16 "
                        "--log-steps 5 --log-repeats 1 --log-dir " +
                        dir_.string() + " --csv " + csv));
  using Keys = std::set<std::string>;
  EXPECT_EQ(keys(j), (Keys{"bf16", "dense_512x512_tanh_samples_per_s", "env_steps_per_s", "hdf5_logging",
                           "inference_samples_per_s", "load_average_end", "load_average_start", "machine",
                           "ppo_update_sample_epochs_per_s", "training_samples_per_s", "warnings", "workload"}));
  EXPECT_EQ(keys(j["machine"]),
            (Keys{"cpu", "fma_peak_gflops", "fma_peak_gflops_per_thread", "fma_peak_gflops_range", "hardware_threads",
                  "memory_bandwidth_gbytes_per_s", "memory_bandwidth_gbytes_per_s_range", "threads"}));
  for (const char* k : {"fma_peak_gflops", "memory_bandwidth_gbytes_per_s"}) {  // slowest <= median <= fastest
    const json& range = j["machine"][std::string(k) + "_range"];
    ASSERT_EQ(range.size(), 2u) << k;
    EXPECT_LE(range[0].get<double>(), j["machine"][k].get<double>()) << k;
    EXPECT_LE(j["machine"][k].get<double>(), range[1].get<double>()) << k;
  }
  EXPECT_TRUE(j["warnings"].is_array());
  EXPECT_EQ(keys(j["workload"]), (Keys{"env_steps_per_repeat", "env_worlds", "inference_batch", "inference_towers",
                                       "ppo_minibatch", "ppo_update", "repeats"}));
  EXPECT_EQ(keys(j["env_steps_per_s"]), (Keys{"buttons", "goal", "push"}));
  for (const auto& [task, e] : j["env_steps_per_s"].items())
    EXPECT_EQ(keys(e), (Keys{"bytes_per_step", "fast", "fraction_of_memory_bandwidth", "plain", "ratio"})) << task;
  const char* kernels[] = {"dense_512x512_tanh_samples_per_s", "inference_samples_per_s",
                           "ppo_update_sample_epochs_per_s"};
  for (const char* k : kernels) {
    EXPECT_EQ(keys(j[k]), (Keys{"fast", "fraction_of_fma_peak", "gflops", "plain", "ratio"})) << k;
    EXPECT_EQ(keys(j["bf16"][k]), (Keys{"fast", "fp32", "fraction_of_peak", "gflops", "plain", "ratio_to_fp32"})) << k;
    EXPECT_EQ(j["bf16"][k]["fp32"], j[k]["fast"]) << k;  // the FP32 figure of the same run
  }
  EXPECT_EQ(keys(j["bf16"]), (Keys{"dense_512x512_tanh_samples_per_s", "inference_samples_per_s", "path",
                                   "paths_available", "peak_gflops", "peak_source", "ppo_update_sample_epochs_per_s"}));
  EXPECT_EQ(keys(j["training_samples_per_s"]), (Keys{"paper", "small"}));
  for (const auto& [size, e] : j["training_samples_per_s"].items())
    EXPECT_EQ(keys(e), (Keys{"fast", "fraction_of_fma_peak", "network_flops_per_sample", "plain", "plain_seconds",
                             "ratio", "samples_per_s", "seconds", "steps_per_update", "tower", "updates", "worlds"}))
        << size;
  const json& h = j["hdf5_logging"];
  EXPECT_EQ(keys(h), (Keys{"agent_3x512", "agent_3x64", "plain_write_mbytes_per_s", "random_policy", "workload"}));
  EXPECT_EQ(keys(h["workload"]),
            (Keys{"compress", "flush_every", "folder", "repeats", "steps", "task", "threads", "worlds"}));
  for (const char* k : {"random_policy", "agent_3x64", "agent_3x512"})
    EXPECT_EQ(keys(h[k]),
              (Keys{"fraction_of_plain_write", "mbytes_per_run", "overhead", "ratio", "steps_per_s_with_logging",
                    "steps_per_s_without_logging", "write_mbytes_per_s", "writer_thread_busy_fraction"}))
        << k;

  // bytes per env step: 6 doubles, 13 floats and 3 integers of state per world, x and y of every
  // button and hazard, read and written; 2 float actions read; observation, reward, cost (float)
  // and done (one byte) written
  for (const auto& [name, task] : {std::pair<const char*, ir2l::sim::Task>{"goal", ir2l::sim::Task::goal},
                                   {"buttons", ir2l::sim::Task::buttons},
                                   {"push", ir2l::sim::Task::push}}) {
    const ir2l::sim::TaskParams p = ir2l::sim::default_task_params(task);
    const double state = 6 * 8 + 13 * 4 + 3 * 4 + 2 * 4 * (p.buttons_num + p.hazards_num);
    EXPECT_EQ(j["env_steps_per_s"][name]["bytes_per_step"].get<double>(),
              2 * state + 2 * 4 + ir2l::sim::kObsDim * 4 + 4 + 4 + 1)
        << name;
  }
  // network FLOPs per trained sample: actor obs-w-w-w-2 and critic obs-w-w-w-1, the rollout's
  // forward and per PPO epoch 3x the forward
  const double epochs = ir2l::rl::TrainConfig{}.ppo.epochs;
  for (const auto& [size, width] : {std::pair<const char*, double>{"small", 64}, {"paper", 512}}) {
    const double w = width, macs = 2 * (ir2l::sim::kObsDim * w + 2 * w * w) + 2 * w + w;
    EXPECT_EQ(j["training_samples_per_s"][size]["network_flops_per_sample"].get<double>(), 2 * macs * (1 + epochs * 3))
        << size;
  }

  // the CSV: its header, one row per figure in this order with its limit, the JSON's numbers
  std::ifstream in(csv);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "figure,fast,plain,ratio,fraction_of_limit,limit,threads,cpu");
  std::vector<std::pair<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = split(line);
    ASSERT_GE(cells.size(), 8u) << line;
    rows.emplace_back(cells[0], cells[5]);
    if (cells[0] == "env_steps_per_s_goal") {
      EXPECT_EQ(json::parse(cells[1]), j["env_steps_per_s"]["goal"]["fast"]);
      EXPECT_EQ(json::parse(cells[4]), j["env_steps_per_s"]["goal"]["fraction_of_memory_bandwidth"]);
    }
    if (cells[0] == "hdf5_logged_steps_per_s_agent_3x64") {
      EXPECT_EQ(json::parse(cells[1]), h["agent_3x64"]["steps_per_s_with_logging"]);
      EXPECT_EQ(json::parse(cells[2]), h["agent_3x64"]["steps_per_s_without_logging"]);
    }
  }
  const std::string bf16_peak = "bf16_peak_" + j["bf16"]["path"].get<std::string>();
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"env_steps_per_s_buttons", "memory_bandwidth"},
      {"env_steps_per_s_goal", "memory_bandwidth"},
      {"env_steps_per_s_push", "memory_bandwidth"},
      {"dense_512x512_tanh_samples_per_s", "fma_peak"},
      {"inference_samples_per_s", "fma_peak"},
      {"ppo_update_sample_epochs_per_s", "fma_peak"},
      {"bf16_dense_512x512_tanh_samples_per_s", bf16_peak},
      {"bf16_inference_samples_per_s", bf16_peak},
      {"bf16_ppo_update_sample_epochs_per_s", bf16_peak},
      {"training_samples_per_s_paper", "fma_peak"},
      {"training_samples_per_s_small", "fma_peak"},
      {"hdf5_logged_steps_per_s_random_policy", "plain_sequential_write"},
      {"hdf5_logged_steps_per_s_agent_3x64", "plain_sequential_write"},
      {"hdf5_logged_steps_per_s_agent_3x512", "plain_sequential_write"}};
  EXPECT_EQ(rows, expected);
}

TEST_F(BenchReport, TextTableKeepsItsLines) {
  const std::string out = bench("--no-train --no-log --precision bf16");
  // each line up to its first double blank or " (" (the numbers after it vary in width)
  std::vector<std::string> labels;
  std::stringstream ss(out);
  for (std::string line; std::getline(ss, line);) {
    if (line.rfind("warning: ", 0) == 0) continue;  // a limit's probes disagreed on a loaded machine
    labels.push_back(line.rfind('(', 0) == 0 ? "(" : line.substr(0, std::min(line.find("  "), line.find(" ("))));
  }
  const std::vector<std::string> expected = {"machine: ",  // then the CPU's name: not compared
                                             "figure",
                                             "env steps/s, buttons",
                                             "env steps/s, goal",
                                             "env steps/s, push",
                                             "dense_512x512_tanh_samples_per_s",
                                             "inference_samples_per_s",
                                             "ppo_update_sample_epochs_per_s",
                                             "BF16",
                                             "figure",
                                             "dense_512x512_tanh_samples_per_s",
                                             "inference_samples_per_s",
                                             "ppo_update_sample_epochs_per_s",
                                             "("};
  ASSERT_EQ(labels.size(), expected.size()) << out;
  for (size_t i = 1; i < labels.size(); ++i) EXPECT_EQ(labels[i], expected[i]) << out;
  EXPECT_EQ(out.rfind("machine: ", 0), 0u) << out;
  EXPECT_NE(out.find("\nfigure                                                 fast     plain twin    ratio     of "
                     "limit\n"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("\nfigure (bf16)                                          bf16  fp32 same run    ratio      of "
                     "peak\n"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("\n(env: of memory bandwidth, bytes moved per step"), std::string::npos) << out;
}

}  // namespace
