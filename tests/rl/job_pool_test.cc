// The job pool's order: a job starts once its dependencies are done, the ready job of highest
// priority first, list order among equals; a failure is rethrown naming the job, with the job's own
// exception nested in it.
#include "rl/job_pool.h"

#include <gtest/gtest.h>

#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace ir2l::rl {
namespace {

std::vector<PoolJob> jobs_logging(std::vector<std::string>& log, std::mutex& mu, const std::vector<int>& priorities,
                                  const std::vector<std::vector<int>>& deps) {
  std::vector<PoolJob> jobs;
  for (std::size_t i = 0; i < priorities.size(); ++i) {
    const std::string name(1, static_cast<char>('a' + i));
    jobs.push_back({name,
                    deps[i],
                    [&log, &mu, name] {
                      std::lock_guard<std::mutex> lock(mu);
                      log.push_back(name);
                    },
                    {},
                    priorities[i]});
  }
  return jobs;
}

TEST(JobPool, OneWorkerStartsTheReadyJobOfHighestPriorityFirst) {
  std::vector<std::string> log;
  std::mutex mu;
  // c depends on a; d has the highest priority; b and c share one
  std::vector<PoolJob> jobs = jobs_logging(log, mu, {0, 1, 1, 2}, {{}, {}, {0}, {}});
  run_job_pool(jobs, 1, "job");
  EXPECT_EQ(log, (std::vector<std::string>{"d", "b", "a", "c"}));
}

TEST(JobPool, WithoutPrioritiesListOrderAndDependenciesDecide) {
  std::vector<std::string> log;
  std::mutex mu;
  std::vector<PoolJob> jobs = jobs_logging(log, mu, {0, 0, 0}, {{2}, {}, {}});
  run_job_pool(jobs, 1, "job");
  EXPECT_EQ(log, (std::vector<std::string>{"b", "c", "a"}));
}

TEST(JobPool, AFailureIsRethrownNamingTheJobAndStopsNewOnes) {
  std::vector<std::string> log;
  std::mutex mu;
  std::vector<PoolJob> jobs = jobs_logging(log, mu, {0, 0}, {{}, {}});
  jobs[0].run = [] { throw std::invalid_argument("boom"); };
  try {
    run_job_pool(jobs, 1, "run");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "run a failed: boom");
    // the job's own error, as it was thrown: a caller tells bad input from a failure while running
    try {
      std::rethrow_if_nested(e);
      ADD_FAILURE() << "nothing nested";
    } catch (const std::invalid_argument& inner) {
      EXPECT_STREQ(inner.what(), "boom");
    }
  }
  EXPECT_TRUE(log.empty());
}

TEST(JobPool, AFailureWithoutAMessageStillStopsThePool) {
  std::vector<std::string> log;
  std::mutex mu;
  std::vector<PoolJob> jobs = jobs_logging(log, mu, {0, 0}, {{}, {}});
  jobs[0].run = [] { throw std::runtime_error(""); };
  try {
    run_job_pool(jobs, 1, "run");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "run a failed: unknown error");
  }
  EXPECT_TRUE(log.empty());
  jobs[0].run = [] { throw 7; };  // not a std::exception
  jobs[0].error = nullptr;
  EXPECT_THROW(run_job_pool(jobs, 1, "run"), std::runtime_error);
  EXPECT_TRUE(log.empty());
}

}  // namespace
}  // namespace ir2l::rl
