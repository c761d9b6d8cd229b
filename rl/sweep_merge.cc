// ir2l sweep --merge: shard folders of one sweep into one (rl/sweep_internal.h).
#include <cstdio>
#include <set>

#include "common/atomic_file.h"
#include "rl/sweep_internal.h"

namespace ir2l::rl {

using namespace sweep_detail;

void merge_sweeps(const std::vector<std::string>& dirs, const std::string& out_dir, bool overwrite) {
  if (dirs.empty()) throw ConfigError("--merge: no shard folders given");
  if (out_dir.empty()) throw ConfigError("--out is required");
  std::vector<json> docs;
  for (const std::string& d : dirs) {
    const fs::path p = fs::path(d) / "sweep.json";
    if (!fs::exists(p)) throw ConfigError("--merge: " + d + ": not a sweep folder (no sweep.json)");
    docs.push_back(read_json(p));
    std::error_code ec;
    if (fs::exists(out_dir) && fs::equivalent(fs::path(d), fs::path(out_dir), ec))
      throw ConfigError("--merge: --out " + out_dir + " is one of the shard folders");
  }
  for (std::size_t i = 1; i < docs.size(); ++i)
    if (identity(docs[i]) != identity(docs[0]))
      throw ConfigError("--merge: " + dirs[i] + " holds a different sweep than " + dirs[0] +
                        " (sweep.json differs in '" + spec_difference(docs[i], docs[0]) + "')");
  const fs::path out(out_dir);
  if (!is_empty_dir(out)) {
    if (!overwrite) throw OutputError(out_dir + ": exists (pass --overwrite to replace it)");
    if (!fs::exists(out / "sweep.json"))
      throw OutputError(out_dir + ": exists and is not a sweep folder; refusing to overwrite");
    fs::remove_all(out);
  }
  fs::create_directories(out / "trials");
  auto copy_first = [&](const fs::path& rel, const char* marker) {
    for (const std::string& d : dirs)
      if (fs::exists(fs::path(d) / rel / marker)) {
        fs::create_directories((out / rel).parent_path());
        fs::copy(fs::path(d) / rel, out / rel, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
        return true;
      }
    return false;
  };
  copy_first("phase1", "final_eval.json");
  std::set<std::uint64_t> seeds;
  int missing = 0;
  for (const json& t : docs[0]["trials"]) {
    seeds.insert(t["seed"].get<std::uint64_t>());
    if (!copy_first(fs::path("trials") / t["name"].get<std::string>(), "trial.json")) ++missing;
  }
  for (std::uint64_t s : seeds) copy_first(fs::path("baseline") / ("seed" + std::to_string(s)), "final_eval.json");
  json doc = docs[0];
  doc["shard"] = "";
  doc["merged_from"] = dirs;
  write_atomic(out / "sweep.json", doc.dump(2) + "\n");
  write_atomic(out / "sweep.csv", csv_text(out, doc));
  std::printf("merged %zu folders into %s: %zu trials, %d unfinished\n", dirs.size(),
              (out / "sweep.csv").string().c_str(), docs[0]["trials"].size(), missing);
}

}  // namespace ir2l::rl
