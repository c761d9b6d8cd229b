#include "apps/pipeline_plots.h"

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#ifndef IR2L_SOURCE_DIR
#define IR2L_SOURCE_DIR "."
#endif

namespace ir2l::apps {
namespace fs = std::filesystem;
namespace {

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

int run_shell(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// analysis/ of the working directory, else of the source tree this binary was built from
std::string find_analysis_dir() {
  for (const std::string& base : {std::string("analysis"), std::string(IR2L_SOURCE_DIR) + "/analysis"})
    if (fs::exists(fs::path(base) / "plot_pipeline.py")) return base;
  return "";
}

}  // namespace

bool write_pipeline_plots(const std::string& pipeline_dir) {
  const char* env = std::getenv("IR2L_PYTHON");
  const std::string python = env && *env ? env : "/usr/bin/python3";
  const std::string analysis = find_analysis_dir();
  if (analysis.empty()) {
    std::printf("plots: skipped (analysis/plot_pipeline.py not found)\n");
    return false;
  }
  if (!fs::exists(python) || run_shell(quoted(python) + " -c 'import numpy, h5py, matplotlib' >/dev/null 2>&1") != 0) {
    std::printf(
        "plots: skipped (%s with numpy, h5py and matplotlib not found; apt-get install python3-h5py "
        "python3-matplotlib)\n",
        python.c_str());
    return false;
  }
  const fs::path plots = fs::path(pipeline_dir) / "plots";
  fs::create_directories(plots);
  const std::string log = (plots / "plot.log").string();
  const int rc = run_shell(quoted(python) + " " + quoted(analysis + "/plot_pipeline.py") + " " + quoted(pipeline_dir) +
                           " --out " + quoted(plots.string()) + " >" + quoted(log) + " 2>&1");
  if (rc != 0) {
    std::printf("plots: plot_pipeline.py failed (exit %d), see %s\n", rc, log.c_str());
    return false;
  }
  std::printf("plots: %s\n", plots.string().c_str());
  return true;
}

}  // namespace ir2l::apps
