#include "apps/sweep_mpi.h"

#include <mpi.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "apps/commands.h"
#include "rl/overall_progress.h"
#include "rl/pipeline.h"

namespace ir2l::apps {
namespace {

constexpr int kTagJob = 1;     // rank 0 -> worker: a job's name; "" = no more work
constexpr int kTagReport = 2;  // worker -> rank 0: a report (below)
// Open MPI's blocking calls poll at full speed: a waiting rank probes and sleeps instead, so that it
// takes no core from a rank that trains (a trial can wait minutes for Phase 1)
constexpr auto kPoll = std::chrono::milliseconds(5);

// a job's report: "T" trained, "R" reused (finished before this sweep started), "E<code><error>"
// failed, with the exit code its error calls for (exit_code_of: 2 bad input, 1 a failure while running)
struct Report {
  std::string error;  // "" if the job succeeded
  int code = 1;       // the exit code of `error`
  bool reused = false;
};
std::string encode(const Report& r) {
  return !r.error.empty() ? "E" + std::to_string(r.code) + r.error : (r.reused ? "R" : "T");
}
Report decode(const std::string& text) {
  if (text == "T" || text == "R") return {"", 1, text == "R"};
  if (text.size() > 2 && text[0] == 'E' && (text[1] == '1' || text[1] == '2')) return {text.substr(2), text[1] - '0'};
  return {"malformed report '" + text + "'", 1};
}

void send_text(const std::string& text, int to, int tag) {
  MPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, to, tag, MPI_COMM_WORLD);
}

// a message with `tag` from `from` (or MPI_ANY_SOURCE) if one has arrived
bool try_receive(int from, int tag, std::string* text, int* source) {
  int arrived = 0;
  MPI_Status st;
  MPI_Iprobe(from, tag, MPI_COMM_WORLD, &arrived, &st);
  if (!arrived) return false;
  int n = 0;
  MPI_Get_count(&st, MPI_CHAR, &n);
  text->assign(static_cast<std::size_t>(n), '\0');
  MPI_Recv(text->data(), n, MPI_CHAR, st.MPI_SOURCE, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  *source = st.MPI_SOURCE;
  return true;
}

std::string what_of(const std::exception& e) {
  const std::string w = e.what();
  return w.empty() ? "unknown error" : w;
}

// one line, then every rank stops with `code` (unfinished trials have no marker: a rerun redoes
// them): exit_code_of the error, 2 for bad input, 1 for a failure while running
const char* g_command = "sweep";  // the command the messages name

[[noreturn]] void abort_all(const std::string& what, int code = 2) {
  std::fprintf(stderr, "ir2l %s: %s\n", g_command, what.c_str());
  std::fflush(stderr);
  std::fflush(stdout);
  MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

// what the queue needs of a session (rl::SweepSession, rl::PipelineSession): jobs by name, each
// after the jobs it depends on; any rank can run any job
class QueueSession {
 public:
  virtual ~QueueSession() = default;
  virtual void prepare(const std::string& workers) = 0;
  virtual int threads() const = 0;
  virtual std::vector<std::pair<std::string, std::vector<int>>> jobs() const = 0;
  virtual double job_samples(const std::string& name) const = 0;
  virtual bool run_job(const std::string& name) const = 0;
  virtual void job_done(const std::string& name, bool trained) = 0;
  virtual void on_failure() {}  // before every rank stops
  virtual void finish() = 0;
};

class SweepQueue : public QueueSession {
 public:
  explicit SweepQueue(const rl::SweepOptions& o) : s_(o) {}
  void prepare(const std::string& w) override { s_.prepare(w); }
  int threads() const override { return s_.threads_per_trial(); }
  std::vector<std::pair<std::string, std::vector<int>>> jobs() const override {
    std::vector<std::pair<std::string, std::vector<int>>> out;
    int phase1 = -1;
    for (const auto& j : s_.jobs()) {
      if (j.name == "phase1") phase1 = static_cast<int>(out.size());
      std::vector<int> deps;
      if (j.after_phase1 && phase1 >= 0) deps.push_back(phase1);
      out.emplace_back(j.name, deps);
    }
    return out;
  }
  double job_samples(const std::string& n) const override { return s_.job_samples(n); }
  bool run_job(const std::string& n) const override { return s_.run_job(n); }
  void job_done(const std::string& n, bool) override { s_.job_done(n); }
  void on_failure() override { s_.write_table(); }
  void finish() override { s_.finish(); }

 private:
  rl::SweepSession s_;
};

class PipelineQueue : public QueueSession {
 public:
  explicit PipelineQueue(const rl::PipelineOptions& o) : s_(o) {}
  void prepare(const std::string& w) override { s_.prepare(w); }
  int threads() const override { return s_.threads_per_run(); }
  std::vector<std::pair<std::string, std::vector<int>>> jobs() const override {
    std::vector<std::pair<std::string, std::vector<int>>> out;
    for (const auto& j : s_.jobs()) out.emplace_back(j.name, j.deps);
    return out;
  }
  double job_samples(const std::string& n) const override { return s_.job_samples(n); }
  bool run_job(const std::string& n) const override { return s_.run_job(n); }
  void job_done(const std::string& n, bool trained) override { s_.job_done(n, trained); }
  void finish() override { report = s_.finish(); }
  rl::PipelineReport report;

 private:
  rl::PipelineSession s_;
};

using Factory = std::function<std::unique_ptr<QueueSession>()>;

// rank 0's own worker: one job at a time on a thread (MPI stays on the main thread)
class LocalWorker {
 public:
  ~LocalWorker() {
    if (thread_.joinable()) thread_.join();
  }
  bool idle() const { return !thread_.joinable(); }
  void start(const QueueSession& session, const std::string& name) {
    done_ = false;
    report_ = {};
    thread_ = std::thread([this, &session, name] {
      try {
        report_.reused = session.run_job(name);
      } catch (const std::exception& e) {
        report_ = {what_of(e), exit_code_of(e)};
      }
      done_ = true;
    });
  }
  // true once the running job has ended; its report in *report
  bool finished(Report* report) {
    if (idle() || !done_) return false;
    thread_.join();
    *report = report_;
    return true;
  }

 private:
  std::thread thread_;
  std::atomic<bool> done_{false};
  Report report_;
};

// returns the session (rank 0's, finished)
std::unique_ptr<QueueSession> run_master(const Factory& make, int ranks, bool quiet, int jobs_flag) {
  std::unique_ptr<QueueSession> session;
  try {
    session = make();
    if (jobs_flag > 0 && !quiet)
      std::printf("%s: --mpi runs one job per rank; --jobs %d is not used\n", g_command, jobs_flag);
    session->prepare(std::to_string(ranks) + " ranks x " + std::to_string(session->threads()) + " threads");
  } catch (const std::exception& e) {
    abort_all(what_of(e), exit_code_of(e));  // nothing was started; a refused DIR is untouched
  }
  const std::vector<std::pair<std::string, std::vector<int>>> jobs = session->jobs();
  std::vector<int> state(jobs.size(), 0);                         // 0 waiting, 1 running, 2 done
  std::vector<int> running(static_cast<std::size_t>(ranks), -1);  // the job each rank runs
  LocalWorker local;
  std::size_t finished = 0;
  std::vector<double> samples;
  for (const auto& j : jobs) samples.push_back(session->job_samples(j.first));
  rl::OverallProgress progress(std::move(samples));
  const auto t0 = std::chrono::steady_clock::now();

  auto next_ready = [&]() -> int {
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      if (state[i] != 0) continue;
      bool ready = true;
      for (int d : jobs[i].second) ready = ready && state[static_cast<std::size_t>(d)] == 2;
      if (ready) return static_cast<int>(i);
    }
    return -1;
  };
  auto on_report = [&](int rank, const Report& report) {
    const int j = running[static_cast<std::size_t>(rank)];
    running[static_cast<std::size_t>(rank)] = -1;
    const std::string& name = jobs[static_cast<std::size_t>(j)].first;
    try {
      if (!report.error.empty()) {
        session->on_failure();  // the sweep's table: the trials finished so far
        abort_all(
            std::string(g_command) + " run " + name + " failed on rank " + std::to_string(rank) + ": " + report.error,
            report.code);
      }
      state[static_cast<std::size_t>(j)] = 2;
      ++finished;
      session->job_done(name, !report.reused);
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const std::string line = progress.done(j, name, !report.reused, elapsed);
      if (!quiet) {
        std::printf("[%s] %s\n", g_command, line.c_str());
        std::fflush(stdout);
      }
    } catch (const std::exception& e) {
      abort_all(what_of(e), exit_code_of(e));
    }
  };

  while (finished < jobs.size()) {
    bool event = false;
    for (int r = 0; r < ranks; ++r) {
      if (running[static_cast<std::size_t>(r)] >= 0) continue;
      const int j = next_ready();
      if (j < 0) break;
      state[static_cast<std::size_t>(j)] = 1;
      running[static_cast<std::size_t>(r)] = j;
      if (r == 0)
        local.start(*session, jobs[static_cast<std::size_t>(j)].first);
      else
        send_text(jobs[static_cast<std::size_t>(j)].first, r, kTagJob);
      event = true;
    }
    Report report;
    std::string text;
    int source = 0;
    if (local.finished(&report)) {
      on_report(0, report);
      event = true;
    }
    while (try_receive(MPI_ANY_SOURCE, kTagReport, &text, &source)) {
      on_report(source, decode(text));
      event = true;
    }
    if (!event) std::this_thread::sleep_for(kPoll);
  }
  for (int r = 1; r < ranks; ++r) send_text("", r, kTagJob);
  try {
    session->finish();
  } catch (const std::exception& e) {
    abort_all(what_of(e), exit_code_of(e));
  }
  return session;
}

void run_worker(const Factory& make) {
  std::unique_ptr<QueueSession> session;  // built at the first job: rank 0 has prepared DIR by then
  for (;;) {
    std::string name;
    int source = 0;
    while (!try_receive(0, kTagJob, &name, &source)) std::this_thread::sleep_for(kPoll);
    if (name.empty()) return;
    Report report;
    try {
      if (!session) session = make();
      report.reused = session->run_job(name);
    } catch (const std::exception& e) {
      report = {what_of(e), exit_code_of(e)};
    }
    send_text(encode(report), 0, kTagReport);
  }
}

// MPI_Init_thread ... MPI_Finalize around the queue; the session rank 0 finished (null elsewhere)
std::unique_ptr<QueueSession> run_queue(const Factory& master, const Factory& worker, bool quiet, int jobs_flag) {
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  if (provided < MPI_THREAD_FUNNELED && rank == 0)
    abort_all("--mpi: the MPI library does not provide MPI_THREAD_FUNNELED (rank 0 trains on a thread of its own)");
  std::unique_ptr<QueueSession> session;
  if (rank == 0)
    session = run_master(master, ranks, quiet, jobs_flag);
  else
    run_worker(worker);
  MPI_Finalize();
  return session;
}

}  // namespace

bool run_sweep_mpi(const rl::SweepOptions& opt) {
  g_command = "sweep";
  rl::SweepOptions quiet = opt;
  quiet.quiet = true;
  const auto session = run_queue([&opt] { return std::make_unique<SweepQueue>(opt); },
                                 [&quiet] { return std::make_unique<SweepQueue>(quiet); }, opt.quiet, opt.jobs);
  return session != nullptr;
}

bool run_pipeline_mpi(const rl::PipelineOptions& opt, rl::PipelineReport* report) {
  g_command = "pipeline";
  const auto session = run_queue([&opt] { return std::make_unique<PipelineQueue>(opt); },
                                 [&opt] { return std::make_unique<PipelineQueue>(opt); }, false, opt.jobs);
  if (!session) return false;
  if (report) *report = static_cast<const PipelineQueue&>(*session).report;
  return true;
}

}  // namespace ir2l::apps
