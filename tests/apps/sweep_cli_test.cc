// ir2l sweep through the binary at the sweep-smoke scale (2 x 2 grid, 1 seed): the MPI work queue
// (`mpirun -np 2 ir2l sweep --mpi`, with a resume after a simulated kill) and --shard 1/2 + 2/2 +
// --merge give the plain run's sweep.csv except wall_s; --mpi's flag errors and a failed job
// (one line, every rank stopped, exit 1). The MPI tests skip only in a build without MPI.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tests/apps/recording_test_util.h"
#include "tests/csv_table.h"

namespace {

namespace fs = std::filesystem;

using ir2l::testing::parse_csv;
using ir2l::testing::slurp;
using ir2l::testing::Table;

struct Result {
  int code;
  std::string out, err;
};

using ir2l::testing::count_lines;

// DIR/sweep.csv parsed, without the wall-time column (the only one that differs between two runs)
Table table_without_wall(const fs::path& dir) {
  Table t = parse_csv(slurp(dir / "sweep.csv"));
  if (t.empty()) return t;
  std::size_t wall = t[0].size();
  for (std::size_t i = 0; i < t[0].size(); ++i)
    if (t[0][i] == "wall_s") wall = i;
  EXPECT_LT(wall, t[0].size()) << "no wall_s column in " << dir;
  for (auto& r : t)
    if (wall < r.size()) r.erase(r.begin() + static_cast<std::ptrdiff_t>(wall));
  return t;
}

const std::string kSweep = std::string("sweep --preset ") + IR2L_SOURCE_DIR +
                           "/data/experiments/sweep-smoke.toml --grid instinct.hazard_punishment=1,100 "
                           "--grid instinct.activation_discount=0.1,0.3 --seeds 1";

#ifdef IR2L_MPIEXEC
// runs as root and in a bare chroot: no rsh/ssh launcher (plm isolated: this host only), shared
// memory without the single-copy (ptrace) path, no core binding (ranks train on threads)
// In the sanitizer build LeakSanitizer reports Open MPI's own allocations at exit (MCA components
// it dlopens and unloads, ompi_op_base_op_select, ...): leak checking is off for the ranks (and only
// there); every other ASan / UBSan check stays on.
#if IR2L_SANITIZE
const std::string kRankEnv = "ASAN_OPTIONS=detect_leaks=0 ";
const std::string kRankEnvFlag = " -x ASAN_OPTIONS";
#else
const std::string kRankEnv, kRankEnvFlag;
#endif
const std::string kMpirun = kRankEnv + "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 " + IR2L_MPIEXEC +
                            kRankEnvFlag +
                            " -q --oversubscribe --bind-to none --mca plm isolated --mca btl self,vader "
                            "--mca btl_vader_single_copy_mechanism none";
#endif

class SweepCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(fs::temp_directory_path() / ("ir2l_sweep_cli_test_" + std::to_string(::getpid())));
    fs::remove_all(*root_);
    fs::create_directories(*root_);
    const Result r = run(kSweep + " --jobs 2 --out " + (*root_ / "plain").string());
    ASSERT_EQ(r.code, 0) << r.err;
    ASSERT_EQ(parse_csv(slurp(*root_ / "plain" / "sweep.csv")).size(), 5u);  // header + 2x2 trials
  }
  static void TearDownTestSuite() {
    fs::remove_all(*root_);
    delete root_;
  }
  static fs::path dir(const std::string& name) { return *root_ / name; }

  // `prefix` runs the binary (e.g. under mpirun); stdout and stderr are captured
  static Result run(const std::string& args, const std::string& prefix = "") {
    static int n = 0;
    const std::string k = std::to_string(n++);
    const fs::path out = *root_ / ("stdout" + k + ".txt"), err = *root_ / ("stderr" + k + ".txt");
    const std::string cmd =
        prefix + (prefix.empty() ? "" : " ") + IR2L_BINARY + " " + args + " >" + out.string() + " 2>" + err.string();
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
  }
#ifdef IR2L_MPIEXEC
  static Result mpi(int ranks, const std::string& args) {
    EXPECT_NE(std::string(IR2L_MPIEXEC), "")
        << "a build with MPI but no mpiexec (scripts/setup.sh installs openmpi-bin)";
    return run(args, kMpirun + " -np " + std::to_string(ranks));
  }
#endif
  static fs::path* root_;
};
fs::path* SweepCli::root_ = nullptr;

TEST_F(SweepCli, ShardsAndMergeGiveThePlainTable) {
  const std::string s1 = dir("shard1").string(), s2 = dir("shard2").string(), m = dir("merged").string();
  ASSERT_EQ(run(kSweep + " --jobs 1 --shard 1/2 --out " + s1).code, 0);
  ASSERT_EQ(run(kSweep + " --jobs 1 --shard 2/2 --out " + s2).code, 0);
  EXPECT_EQ(parse_csv(slurp(fs::path(s1) / "sweep.csv")).size(), 3u);
  const Result r = run("sweep --merge " + s1 + " " + s2 + " --out " + m);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(table_without_wall(m), table_without_wall(dir("plain")));
}

// analysis/plot_sweep.py on the 2 x 2 table: the Pareto plot and the heatmap, both real figures
TEST_F(SweepCli, PlotSweepDrawsParetoAndHeatmap) {
  if (!ir2l::apps::testing::have_plotting_python()) GTEST_SKIP() << "no /usr/bin/python3 with numpy, h5py, matplotlib";
  const fs::path out = dir("plots");
  const std::string plot = "/usr/bin/python3 " + std::string(IR2L_SOURCE_DIR) + "/analysis/plot_sweep.py " +
                           (dir("plain") / "sweep.csv").string() + " --out " + out.string() + " >/dev/null";
  ASSERT_EQ(std::system(plot.c_str()), 0);
  const std::string check = "/usr/bin/python3 " + std::string(IR2L_APPS_TEST_DIR) + "/check_png.py " +
                            (out / "pareto.png").string() + " " + (out / "heatmap.png").string();
  EXPECT_EQ(std::system(check.c_str()), 0);
}

TEST_F(SweepCli, MpiFlagErrorsAreOneLineAndExit2) {
  const fs::path out = dir("mpi_flags");
  for (const auto& [flags, needle] : std::vector<std::pair<std::string, std::string>>{
           {kSweep + " --mpi --shard 1/2 --out " + out.string(), "--mpi cannot be combined with --shard"},
           {"sweep --mpi --merge " + dir("plain").string() + " --out " + out.string(),
            "--mpi cannot be combined with --merge"},
           {kSweep + " --mpi --stop-after 1h --out " + out.string(), "--mpi cannot be combined with --stop-after"}}) {
    const Result r = run(flags);
#ifdef IR2L_MPIEXEC
    const std::string expected = needle;
#else
    const std::string expected = "built without MPI";
#endif
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
}

#ifdef IR2L_MPIEXEC

TEST_F(SweepCli, MpiWorkQueueGivesThePlainTableAndResumes) {
  const fs::path d = dir("mpi");
  // a kill after two trials ...
  Result r = mpi(2, kSweep + " --mpi --max-trials 2 --out " + d.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("0 finished, 2 to run, 2 ranks x 1 threads"), std::string::npos) << r.out;
  // rank 0 prints the overall progress as jobs finish, the last one "all done"
  EXPECT_NE(r.out.find("[sweep] run 1/"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("env samples"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| all done"), std::string::npos) << r.out;
  EXPECT_EQ(slurp(d / "sweep.json"), slurp(dir("plain") / "sweep.json"));
  EXPECT_EQ(parse_csv(slurp(d / "sweep.csv")).size(), 3u);
  std::map<std::string, fs::file_time_type> finished;
  for (const auto& e : fs::directory_iterator(d / "trials"))
    finished[e.path().filename().string()] = fs::last_write_time(e.path() / "trial.json");
  ASSERT_EQ(finished.size(), 2u);
  // ... and one killed half-way (a folder without its marker)
  const fs::path half = d / "trials" / "instinct.hazard_punishment=100,instinct.activation_discount=0.3,seed=1";
  ASSERT_FALSE(finished.count(half.filename().string()));
  fs::create_directories(half / "phase2");
  std::ofstream(half / "phase2" / "junk") << "x";
  // the same command again: the finished trials are skipped, the others redone
  r = mpi(2, kSweep + " --mpi --out " + d.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("2 finished, 2 to run"), std::string::npos) << r.out;
  for (const auto& [name, t] : finished) EXPECT_EQ(fs::last_write_time(d / "trials" / name / "trial.json"), t) << name;
  EXPECT_FALSE(fs::exists(half / "phase2" / "junk"));
  EXPECT_TRUE(fs::exists(half / "trial.json"));
  EXPECT_EQ(table_without_wall(d), table_without_wall(dir("plain")));
  // three ranks on the finished folder: nothing to run; the plain command agrees
  r = mpi(3, kSweep + " --mpi --out " + d.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("4 finished, 0 to run"), std::string::npos) << r.out;
  r = run(kSweep + " --out " + d.string());
  EXPECT_NE(r.out.find("4 finished, 0 to run"), std::string::npos) << r.out;
}

TEST_F(SweepCli, MpiBadInputIsOneLineFromRankZero) {
  const fs::path out = dir("mpi_bad");
  const Result r = mpi(2, kSweep + " --grid instinct.hazard_punishmnt=1,2 --mpi --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("ir2l sweep: --grid: unknown key 'instinct.hazard_punishmnt'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(SweepCli, MpiFailedJobStopsEveryRank) {
  const fs::path d = dir("mpi_fail");
  // the sweep's folder, then a file where rank 1's first job (the baseline) trains
  ASSERT_EQ(run(kSweep + " --max-trials 0 --out " + d.string()).code, 0);
  fs::remove_all(d / "baseline" / "seed1");
  std::ofstream(d / "baseline" / "seed1") << "not a run folder";
  const Result r = mpi(2, kSweep + " --mpi --out " + d.string());
  EXPECT_EQ(r.code, 2) << r.err;  // rank 1's error is bad input (a file where its run folder goes)
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("ir2l sweep: sweep run baseline/seed1 failed on rank 1: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("not a run folder"), std::string::npos) << r.err;
  // no half-written marker: a trial that got to finish has a whole one, and the table lists exactly those
  std::size_t markers = 0;
  for (const auto& e : fs::directory_iterator(d / "trials"))
    if (fs::exists(e.path() / "trial.json")) {
      ++markers;
      EXPECT_TRUE(nlohmann::json::accept(slurp(e.path() / "trial.json"))) << e.path();
    }
  EXPECT_EQ(parse_csv(slurp(d / "sweep.csv")).size(), 1 + markers);
}

// ir2l pipeline --mpi: the same queue over a pipeline's runs, each after the runs it starts from,
// gives a plain run's figures; --only's subset runs under it too
TEST_F(SweepCli, MpiPipelineGivesThePlainRunsFigures) {
  std::ofstream(dir("micro.toml"))
      << "[pipeline]\nseeds = [1, 2]\nmethods = [\"ir2l\", \"random\", \"pretrained\"]\n"
         "[common]\nthreads = 1\nworlds = 2\nepisode_steps = 100\nsteps_per_update = 100\n"
         "eval_episodes = 1\nfinal_eval_episodes = 2\nstatus_every = 0\n"
         "[common.network]\nhidden_width = 8\n[phase1]\nupdates = 1\n[phase2]\nupdates = 1\n"
         "[pretrain]\nupdates = 1\n[transfer]\nupdates = 1\n";
  const std::string base = "pipeline --no-plots --preset " + dir("micro.toml").string() + " --out ";
  Result r = run(base + dir("pipe_plain").string());
  ASSERT_EQ(r.code, 0) << r.err;
  r = mpi(3, base + dir("pipe_mpi").string() + " --mpi --only stages");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("3 ranks x 1 threads"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir("pipe_mpi") / "summary.json"));
  r = mpi(3, base + dir("pipe_mpi").string() + " --mpi --only transfer");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("| all done"), std::string::npos) << r.out;
  for (const char* run : {"phase1", "phase2", "pretrain", "buttons/ir2l/seed2", "push/pretrained/seed1"}) {
    nlohmann::json a = nlohmann::json::parse(slurp(dir("pipe_plain") / run / "final_eval.json"));
    nlohmann::json b = nlohmann::json::parse(slurp(dir("pipe_mpi") / run / "final_eval.json"));
    a.erase("wall_s");
    b.erase("wall_s");
    EXPECT_EQ(a, b) << run;
  }
  const auto stats = [&](const char* d) { return nlohmann::json::parse(slurp(dir(d) / "summary.json"))["statistics"]; };
  EXPECT_EQ(stats("pipe_mpi"), stats("pipe_plain"));
  // a missing stage: one line from rank 0, exit 2
  r = mpi(2, base + dir("pipe_missing").string() + " --mpi --only phase2");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("ir2l pipeline: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("phase1/final_eval.json: missing"), std::string::npos) << r.err;
}

#else

TEST_F(SweepCli, MpiWorkQueueGivesThePlainTableAndResumes) { GTEST_SKIP() << "this build has no MPI (IR2L_MPI=OFF)"; }

#endif

}  // namespace
