// metrics.h5: rows read back as written, kept rows on a resume, readable after a SIGKILL mid-run,
// bad input named.
#include "io/metrics_writer.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "tests/io/rollout_test_util.h"

namespace ir2l::io {
namespace {

const std::vector<std::string> kColumns = {"Train/Epoch", "Metrics/EvalRet", "Metrics/CumCollisions"};

std::vector<double> row_of(int u) { return {static_cast<double>(u), 0.5 * u - 3.0, 10.0 * u * u}; }

TEST(MetricsWriter, RowsReadBackAsWritten) {
  const std::string path = testing::temp_path("metrics_rows.h5");
  {
    MetricsWriter w(path, kColumns, {}, "seed = 1\n", "abc");
    for (int u = 1; u <= 7; ++u) w.append(row_of(u));
    EXPECT_EQ(w.rows(), 7);
  }
  const MetricsTable t = read_metrics(path);
  ASSERT_EQ(t.columns, kColumns);
  ASSERT_EQ(t.rows(), 7u);
  for (int u = 1; u <= 7; ++u)
    for (std::size_t c = 0; c < kColumns.size(); ++c)
      EXPECT_EQ(t.values[static_cast<std::size_t>(u - 1) * kColumns.size() + c], row_of(u)[c]);
  EXPECT_EQ(t.column("Metrics/CumCollisions").back(), 490.0);
  EXPECT_THROW(t.column("nope"), MetricsError);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  std::filesystem::remove(path);
}

TEST(MetricsWriter, ResumeKeepsTheGivenRowsAndAppends) {
  const std::string path = testing::temp_path("metrics_resume.h5");
  {
    MetricsWriter w(path, kColumns, {}, "", "");
    for (int u = 1; u <= 5; ++u) w.append(row_of(u));
  }
  MetricsTable kept = read_metrics(path);
  kept.truncate(3);  // the checkpoint had 3 updates
  {
    MetricsWriter w(path, kColumns, kept, "", "");
    EXPECT_EQ(w.rows(), 3);
    w.append(row_of(4));
  }
  const MetricsTable t = read_metrics(path);
  ASSERT_EQ(t.rows(), 4u);
  EXPECT_EQ(t.column("Train/Epoch"), (std::vector<double>{1, 2, 3, 4}));
  MetricsTable other = kept;
  other.columns[0] = "Train/Other";
  EXPECT_THROW(MetricsWriter(path, kColumns, other, "", ""), MetricsError);
  EXPECT_EQ(read_metrics(path).rows(), 4u);  // the refused writer left the file as it was
  std::filesystem::remove(path);
}

TEST(MetricsWriter, BadInputIsNamed) {
  const std::string path = testing::temp_path("metrics_bad.h5");
  {
    MetricsWriter w(path, kColumns, {}, "", "");
    try {
      w.append({1.0, 2.0});
      FAIL() << "a short row was accepted";
    } catch (const MetricsError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  }
  const std::string text = testing::temp_path("metrics_text.h5");
  std::ofstream(text) << "not hdf5\n";
  try {
    read_metrics(text);
    FAIL() << "a text file was read as metrics";
  } catch (const MetricsError& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_metrics(testing::temp_path("metrics_missing.h5")), MetricsError);
  EXPECT_THROW(MetricsWriter("/nonexistent_dir/metrics.h5", kColumns, {}, "", ""), MetricsError);
  std::filesystem::remove(path);
  std::filesystem::remove(text);
}

// the child of KilledWriterLeavesEveryReportedRow: appends rows until killed, reporting each
TEST(MetricsCrash, Child) {
  const char* fd_env = std::getenv("IR2L_METRICS_CHILD_FD");
  const char* path = std::getenv("IR2L_METRICS_CHILD_PATH");
  if (!fd_env || !path) GTEST_SKIP() << "only run as the child of MetricsCrash.KilledWriterLeavesEveryReportedRow";
  const int fd = std::atoi(fd_env);
  MetricsWriter w(path, kColumns, {}, "", "");
  for (int u = 1;; ++u) {
    w.append(row_of(u));
    const int64_t n = w.rows();
    if (::write(fd, &n, sizeof n) != sizeof n) std::_Exit(3);
  }
}

TEST(MetricsCrash, KilledWriterLeavesEveryReportedRow) {
  for (int delay_us : {0, 50, 400}) {
    SCOPED_TRACE("kill " + std::to_string(delay_us) + " us after the 30th row");
    const std::string path = testing::temp_path("metrics_crash.h5");
    std::filesystem::remove(path);
    const testing::TestChild child =
        testing::spawn_test_child("MetricsCrash.Child", "IR2L_METRICS_CHILD_FD", "IR2L_METRICS_CHILD_PATH", path);
    ASSERT_GE(child.pid, 0);
    const pid_t pid = child.pid;
    int64_t reported = 0;
    for (int k = 0; k < 30; ++k) {
      const std::string failed = testing::read_report(child, &reported);
      ASSERT_TRUE(failed.empty()) << failed;
    }
    if (delay_us > 0) ::usleep(static_cast<useconds_t>(delay_us));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ::close(child.read_fd);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
    const MetricsTable t = read_metrics(path);
    ASSERT_GE(t.rows(), static_cast<std::size_t>(reported));
    for (std::size_t r = 0; r < t.rows(); ++r)
      for (std::size_t c = 0; c < kColumns.size(); ++c)
        ASSERT_EQ(t.values[r * kColumns.size() + c], row_of(static_cast<int>(r) + 1)[c]) << "row " << r;
    std::filesystem::remove(path);
  }
}

}  // namespace
}  // namespace ir2l::io
