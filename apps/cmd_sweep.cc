// ir2l sweep: a grid (or random search) over Phase-2 config keys × seeds, one shared Phase 1,
// IR2L transfer to Buttons (or Push) per trial, the random baseline per seed (rl/sweep.h, docs/SWEEPS.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "git_revision.h"  // generated at build time (cmake/GitRevision.cmake)
#include "apps/commands.h"
#include "apps/interrupt.h"
#include "io/h5.h"
#include "rl/sweep.h"
#if IR2L_HAVE_MPI
#include "apps/sweep_mpi.h"
#endif

namespace ir2l::apps {
namespace {
namespace fs = std::filesystem;

bool parse_double(const std::string& s, double* v) {
  if (s.empty()) return false;
  try {
    std::size_t used = 0;
    *v = std::stod(s, &used);
    return used == s.size();
  } catch (const std::exception&) {
    return false;
  }
}

void write_1d(io::Group& g, const std::string& name, const std::vector<double>& v) {
  io::DatasetOptions o;
  o.chunk_rows = std::max<hsize_t>(1, v.size());
  io::Dataset d = g.create_dataset(name, H5T_IEEE_F64LE, {}, o);
  if (!v.empty()) d.append_rows(v.size(), v.data(), H5T_NATIVE_DOUBLE);
}

// progress.csv as [rows, columns] doubles (empty cells: NaN)
void write_progress(io::Group& g, const std::string& name, const fs::path& csv) {
  std::ifstream in(csv);
  std::string line;
  if (!std::getline(in, line)) return;
  std::vector<std::string> cols;
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) cols.push_back(c);
  std::vector<double> data;
  hsize_t rows = 0;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<double> r(cols.size(), std::numeric_limits<double>::quiet_NaN());
    std::stringstream ls(line);
    std::size_t i = 0;
    for (std::string c; std::getline(ls, c, ',') && i < cols.size(); ++i) parse_double(c, &r[i]);
    data.insert(data.end(), r.begin(), r.end());
    ++rows;
  }
  io::DatasetOptions o;
  o.chunk_rows = std::max<hsize_t>(1, rows);
  io::Dataset d = g.create_dataset(name, H5T_IEEE_F64LE, {static_cast<hsize_t>(cols.size())}, o);
  if (rows > 0) d.append_rows(rows, data.data(), H5T_NATIVE_DOUBLE);
  d.set_attribute("columns", nlohmann::json(cols).dump());
}

// DIR/sweep.h5 (written to a temporary name, renamed into place): attributes schema_version,
// sweep_json, columns; table/<column> float64 per trial row (string-valued swept keys: int64 codes
// with a `levels` attribute; empty cells NaN), table attribute run_folders; curves/<row>/{phase2,
// transfer}: the trial's progress.csv as [updates, columns] with a `columns` attribute
void write_sweep_h5(const std::string& dir) {
  const rl::SweepTable tb = rl::sweep_table(dir);
  const fs::path path = fs::path(dir) / "sweep.h5", tmp = fs::path(dir) / "sweep.h5.tmp";
  {
    io::File f(tmp.string(), io::FileMode::create_truncate);
    f.set_attribute("schema_version", static_cast<int64_t>(1));
    std::ifstream js(fs::path(dir) / "sweep.json");
    std::stringstream spec;
    spec << js.rdbuf();
    f.set_attribute("sweep_json", spec.str());
    f.set_attribute("columns", nlohmann::json(tb.columns).dump());
    io::Group t = f.create_group("table");
    std::vector<std::string> folders;
    for (const auto& r : tb.rows) folders.push_back(r.back());
    t.set_attribute("run_folders", nlohmann::json(folders).dump());
    for (std::size_t c = 0; c + 1 < tb.columns.size(); ++c) {
      std::vector<double> v;
      bool numeric = true;
      for (const auto& r : tb.rows) {
        double x = std::numeric_limits<double>::quiet_NaN();
        if (!r[c].empty() && !parse_double(r[c], &x)) numeric = false;
        v.push_back(x);
      }
      if (numeric) {
        write_1d(t, tb.columns[c], v);
        continue;
      }
      std::vector<std::string> levels;
      std::vector<int64_t> codes;
      for (const auto& r : tb.rows) {
        auto it = std::find(levels.begin(), levels.end(), r[c]);
        if (it == levels.end()) it = levels.insert(levels.end(), r[c]);
        codes.push_back(static_cast<int64_t>(it - levels.begin()));
      }
      io::DatasetOptions o;
      o.chunk_rows = std::max<hsize_t>(1, codes.size());
      io::Dataset d = t.create_dataset(tb.columns[c], H5T_STD_I64LE, {}, o);
      if (!codes.empty()) d.append_rows(codes.size(), codes.data(), H5T_NATIVE_INT64);
      d.set_attribute("levels", nlohmann::json(levels).dump());
    }
    io::Group curves = f.create_group("curves");
    for (std::size_t i = 0; i < tb.rows.size(); ++i) {
      io::Group g = curves.create_group(std::to_string(i));
      g.set_attribute("run_folder", tb.rows[i].back());
      for (const char* stage : {"phase2", "transfer"})
        write_progress(g, stage, fs::path(dir) / tb.rows[i].back() / stage / "progress.csv");
    }
    f.close();
  }
  fs::rename(tmp, path);
  std::printf("wrote %s (%zu trials)\n", path.string().c_str(), tb.rows.size());
}

struct SweepArgs {
  rl::SweepOptions opt;
  std::vector<std::string> merge;
  std::string sweep_file;
  std::string stop_after;  // "" none
  bool h5 = false;
  bool mpi = false;
};

// under mpirun or srun every rank parses the flags: only the first one reports a flag error
bool first_launched_rank() {
  for (const char* v : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK", "SLURM_PROCID"})
    if (const char* r = std::getenv(v)) return std::string(r) == "0";
  return true;
}

}  // namespace

void add_sweep_command(CLI::App& app) {
  auto args = std::make_shared<SweepArgs>();
  rl::SweepOptions& o = args->opt;
  CLI::App* cmd = app.add_subcommand(
      "sweep",
      "Sweep Phase-2 (instinct) config keys (e.g. instinct.hazard_punishment, instinct.paper_d) x seeds: one "
      "shared Phase 1, per trial Phase 2 + IR2L transfer to Buttons (or --target push), the random baseline per seed; "
      "writes DIR/sweep.csv (resumable, shardable; see docs/SWEEPS.md)");
  cmd->add_option("--sweep", args->sweep_file,
                  "Sweep file (TOML: [sweep] preset/seeds/trials, [[grid]] key/values, "
                  "[[random]] key/lo/hi); flags given too override or add to it");
  cmd->add_option("--preset", o.preset, "Preset name (data/experiments/NAME.toml, e.g. sweep-smoke, small) or file");
  cmd->add_option("--grid", o.grid, "KEY=v1,v2,... over a Phase-2 config key (repeatable: cartesian product)");
  cmd->add_option("--random", o.random,
                  "KEY=lo:hi: uniform random search over a numeric key (repeatable; needs --trials)");
  cmd->add_option("--trials", o.random_trials, "Number of random points (with --random)");
  cmd->add_option("--random-seed", o.random_seed, "Seed of the random points");
  cmd->add_option("--seeds", o.seeds, "Seeds per point: 1..N");
  cmd->add_option("--target", o.target, "Transfer task of the trials and the baselines: buttons or push");
  cmd->add_option("--out", o.out_dir, "Sweep folder (sweep.json, sweep.csv, phase1/, baseline/, trials/)")->required();
  cmd->add_option("--jobs", o.jobs, "Trials in parallel (0: threads / threads per trial; capped there)");
  cmd->add_option("--threads", o.threads, "Cores to use in all, jobs x threads per trial (0: all cores)");
  cmd->add_flag("--overwrite", o.overwrite,
                "Delete the sweep folder in --out (same or another sweep, or a merge output) and start afresh");
  cmd->add_option("--shard", o.shard, "k/n: run only the k-th of n slices of the trial list (1-based)");
  cmd->add_option("--stop-after", args->stop_after,
                  "Time limit of this invocation (e.g. 2.5h, 90m, 3600s): past it no job starts, and running ones "
                  "stop after their current update with a checkpoint (exit code 3); the same command again "
                  "continues with the results of an uninterrupted sweep");
  cmd->add_option("--merge", args->merge, "Shard folders of one sweep to combine into --out")->expected(1, -1);
  cmd->add_flag("--h5", args->h5,
                "Also write DIR/sweep.h5: the table and every trial's learning curves (docs/SWEEPS.md)");
  cmd->add_flag("--mpi", args->mpi,
                "Run as an MPI work queue under mpirun/srun: rank 0 hands out the jobs and runs "
                "them too, the other ranks run them (docs/SWEEPS.md)");
  cmd->add_option("--max-trials", o.max_trials, "Start at most this many trials, then stop (testing)")->group("");
  cmd->callback([args, cmd] {
    args->opt.git_revision = IR2L_GIT_REVISION;
    auto load_file = [&] {
      if (!args->sweep_file.empty()) {
        rl::SweepOptions& op = args->opt;
        const rl::SweepOptions given = op;
        rl::load_sweep_file(args->sweep_file, op);  // the file's grid first, then the flags'
        if (cmd->count("--preset")) op.preset = given.preset;
        if (cmd->count("--seeds")) op.seeds = given.seeds;
        if (cmd->count("--trials")) op.random_trials = given.random_trials;
        if (cmd->count("--random-seed")) op.random_seed = given.random_seed;
        if (cmd->count("--jobs")) op.jobs = given.jobs;
        if (cmd->count("--threads")) op.threads = given.threads;
        if (cmd->count("--target")) op.target = given.target;
      }
    };
    if (args->mpi) {
      try {
#if !IR2L_HAVE_MPI
        throw std::invalid_argument(
            "--mpi: this ir2l was built without MPI (install libopenmpi-dev, reconfigure with -DIR2L_MPI=ON)");
#endif
        if (!args->opt.shard.empty() || !args->merge.empty())
          throw std::invalid_argument(std::string("--mpi cannot be combined with ") +
                                      (args->merge.empty() ? "--shard" : "--merge") +
                                      " (the work queue runs the whole trial list into one folder)");
        if (!args->stop_after.empty())
          throw std::invalid_argument(
              "--mpi cannot be combined with --stop-after (the queue runs every job to its end; the same "
              "command continues a killed queue from each run's last checkpoint)");
        load_file();
        if (args->opt.preset.empty()) throw std::invalid_argument("--preset is required");
      } catch (const std::exception& e) {
        if (first_launched_rank()) std::fprintf(stderr, "ir2l sweep: %s\n", e.what());
        std::exit(2);
      }
#if IR2L_HAVE_MPI
      if (run_sweep_mpi(args->opt) && args->h5) run_command("sweep", [&] { write_sweep_h5(args->opt.out_dir); });
#endif
      return;
    }
    run_command("sweep", [&] {
      load_file();
      if (!args->merge.empty()) {
        if (!args->opt.preset.empty() || !args->opt.grid.empty() || !args->opt.shard.empty())
          throw std::invalid_argument(
              "--merge takes only shard folders and --out (the sweep is read from their sweep.json)");
        rl::merge_sweeps(args->merge, args->opt.out_dir, args->opt.overwrite);
        if (args->h5) write_sweep_h5(args->opt.out_dir);
        return;
      }
      if (args->opt.preset.empty()) throw std::invalid_argument("--preset is required (or --merge DIR...)");
      if (!args->stop_after.empty()) args->opt.stop_after_s = parse_duration("--stop-after", args->stop_after);
      stop_on_interrupt();  // not under --mpi (above): mpirun ends the ranks with SIGTERM when one fails
      const rl::SweepReport rep = rl::run_sweep(args->opt);
      if (args->h5) write_sweep_h5(args->opt.out_dir);
      if (rep.stopped) std::exit(kExitStopped);
    });
  });
}

}  // namespace ir2l::apps
