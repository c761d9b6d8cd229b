// ir2l replay: one world, reset with the seed, driven open loop by an actions file (README.md).
#include <cmath>
#include <fstream>
#include <sstream>

#include "apps/commands.h"
#include "common/atomic_file.h"
#include "sim/replay.h"

namespace ir2l::apps {
namespace {

struct ReplayArgs {
  std::string task = "goal", preset, actions, out, robot, box;
  uint64_t seed = 0;
  bool overwrite = false;
};

// "x,y,yaw" -> pose; `what` names the option in errors
sim::Pose parse_pose(const std::string& text, const std::string& what) {
  std::stringstream ss(text);
  std::string part;
  double v[3];
  int n = 0;
  while (std::getline(ss, part, ',')) {
    if (n == 3) throw std::invalid_argument(what + " expects x,y,yaw (three numbers), got '" + text + "'");
    char* end = nullptr;
    v[n] = std::strtod(part.c_str(), &end);
    if (part.empty() || *end != '\0' || !std::isfinite(v[n]))
      throw std::invalid_argument(what + " expects x,y,yaw (finite numbers), got '" + text + "'");
    ++n;
  }
  if (n != 3) throw std::invalid_argument(what + " expects x,y,yaw (three numbers), got '" + text + "'");
  return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
}

// one "u0,u1" line per env step, no header; errors name file and line
std::vector<std::array<double, 2>> read_actions(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot open actions file");
  std::vector<std::array<double, 2>> actions;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string field;
    std::array<double, 2> a{};
    int n = 0;
    while (std::getline(ss, field, ',')) {
      if (n == 2)
        throw std::invalid_argument(path + ":" + std::to_string(lineno) + ": expected 2 columns (u0,u1), got more");
      char* end = nullptr;
      const char* begin = field.c_str();
      a[static_cast<size_t>(n)] = std::strtod(begin, &end);
      while (*end == ' ' || *end == '\t') ++end;
      if (end == begin || *end != '\0')
        throw std::invalid_argument(path + ":" + std::to_string(lineno) + ": column " + std::to_string(n + 1) +
                                    " is not a number: '" + field + "'");
      if (!std::isfinite(a[static_cast<size_t>(n)]))
        throw std::invalid_argument(path + ":" + std::to_string(lineno) + ": column " + std::to_string(n + 1) +
                                    " is not finite: '" + field + "'");
      ++n;
    }
    if (n != 2)
      throw std::invalid_argument(path + ":" + std::to_string(lineno) + ": expected 2 columns (u0,u1), got " +
                                  std::to_string(n));
    actions.push_back(a);
  }
  return actions;
}

void run_replay(const ReplayArgs& args) {
  const sim::TaskParams params = resolve_task(args.task, args.preset);
  sim::ReplayOptions options;
  options.seed = args.seed;
  if (!args.robot.empty()) options.robot = parse_pose(args.robot, "--robot");
  if (!args.box.empty()) options.box = parse_pose(args.box, "--box");
  const auto actions = read_actions(args.actions);
  AtomicFile file(args.out, args.overwrite);
  const auto rows = sim::replay(params, actions, options);
  std::ostream& o = file.stream();
  o << "step,x,y,yaw,vx,vy,wz,box_x,box_y,box_yaw,reward,cost";
  for (int f = 0; f < sim::kObsDim; ++f) o << ",obs_" << f;
  o << "\n";
  o.precision(9);
  for (const sim::ReplayRow& r : rows) {
    o << r.step << ',' << r.x << ',' << r.y << ',' << r.yaw << ',' << r.vx << ',' << r.vy << ',' << r.wz << ','
      << r.box_x << ',' << r.box_y << ',' << r.box_yaw << ',' << r.reward << ',' << r.cost;
    for (float v : r.obs) o << ',' << v;
    o << '\n';
  }
  file.commit();
}

}  // namespace

void add_replay_command(CLI::App& app) {
  auto args = std::make_shared<ReplayArgs>();
  CLI::App* cmd =
      app.add_subcommand("replay", "Drive one world open loop by an actions file and write its trajectory as CSV");
  cmd->add_option("--task", args->task, "Task: goal, buttons or push")->capture_default_str();
  cmd->add_option("--preset", args->preset, "Task preset file (TOML, see data/tasks); overrides --task");
  cmd->add_option("--actions", args->actions, "Actions CSV: one 'u0,u1' line per env step, no header")->required();
  cmd->add_option("--out", args->out, "Trajectory CSV to write")->required();
  cmd->add_option("--seed", args->seed, "Seed of the layout")->capture_default_str();
  cmd->add_option("--robot", args->robot, "Place the robot at x,y,yaw (overrides the sampled layout)");
  cmd->add_option("--box", args->box, "Place the box at x,y,yaw (overrides the sampled layout)");
  cmd->add_flag("--overwrite", args->overwrite, "Replace an existing output file");
  cmd->callback([args] { run_command("replay", [&] { run_replay(*args); }); });
}

}  // namespace ir2l::apps
