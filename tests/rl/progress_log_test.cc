// progress.csv: a new file has every column; a resumed file keeps its own columns (a run started by
// an older build, without the goal columns, goes on without them); a bad header is one error
// naming the file and the column.
#include "rl/progress_log.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/atomic_file.h"
#include "test_util.h"

namespace ir2l::rl {
namespace {

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::string joined(const std::vector<std::string>& cols) {
  std::string s;
  for (std::size_t i = 0; i < cols.size(); ++i) s += (i ? "," : "") + cols[i];
  return s;
}

// row[i] = i + 0.5: every value tells which column it was made for
std::vector<double> numbered_row(std::size_t n) {
  std::vector<double> row(n);
  for (std::size_t i = 0; i < n; ++i) row[i] = static_cast<double>(i) + 0.5;
  return row;
}

TEST(ProgressLog, ANewFileHasEveryColumn) {
  const std::string dir = test::temp_dir("progress_new");
  std::filesystem::create_directories(dir);
  for (bool lagrangian : {false, true}) {
    const std::string path = dir + (lagrangian ? "/lag.csv" : "/plain.csv");
    const std::vector<std::string>& all = progress_columns(lagrangian);
    ASSERT_NE(std::find(all.begin(), all.end(), "Metrics/TrainGoals"), all.end());
    ASSERT_NE(std::find(all.begin(), all.end(), "Metrics/EvalGoals"), all.end());
    std::vector<double> written;
    {
      ProgressLog log(path, -1, lagrangian);
      EXPECT_EQ(log.columns(), all);
      written = log.append(numbered_row(all.size()));
    }
    EXPECT_EQ(written, numbered_row(all.size()));
    const std::vector<std::string> l = lines_of(path);
    ASSERT_EQ(l.size(), 2u);
    EXPECT_EQ(l[0], joined(all));
    EXPECT_EQ(read_progress_header(path, lagrangian), all);
  }
  std::filesystem::remove_all(dir);
}

TEST(ProgressLog, AResumedOlderFileGoesOnInItsOwnColumns) {
  const std::string dir = test::temp_dir("progress_old");
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/progress.csv";
  const std::vector<std::string>& all = progress_columns(false);
  std::vector<std::string> old;  // a file of a build before the goal columns
  for (const std::string& c : all)
    if (c != "Metrics/TrainGoals" && c != "Metrics/EvalGoals") old.push_back(c);
  ASSERT_EQ(old.size() + 2, all.size());
  {
    std::ofstream f(path);
    f << joined(old) << "\n1,2,3\n4,5,6\n7,8,9\n";  // rows as the file has them (not checked)
  }
  std::vector<double> written;
  {
    ProgressLog log(path, 2, false);  // the checkpoint holds 2 updates
    EXPECT_EQ(log.columns(), old);
    written = log.append(numbered_row(all.size()));
  }
  ASSERT_EQ(written.size(), old.size());
  for (std::size_t i = 0; i < old.size(); ++i) {
    const auto at = static_cast<std::size_t>(std::find(all.begin(), all.end(), old[i]) - all.begin());
    EXPECT_EQ(written[i], static_cast<double>(at) + 0.5) << old[i];
  }
  const std::vector<std::string> l = lines_of(path);
  ASSERT_EQ(l.size(), 4u);  // header, the 2 kept rows, the new one
  EXPECT_EQ(l[0], joined(old));
  EXPECT_EQ(l[2], "4,5,6");
  std::ostringstream last;
  last.precision(8);
  for (std::size_t i = 0; i < written.size(); ++i) last << (i ? "," : "") << written[i];
  EXPECT_EQ(l[3], last.str());
  std::filesystem::remove_all(dir);
}

TEST(ProgressLog, ABadHeaderIsOneErrorNamingTheFileAndTheColumn) {
  const std::string dir = test::temp_dir("progress_bad");
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/progress.csv";
  const auto expect_error = [&](const std::string& header, bool lagrangian, const std::string& what) {
    {
      std::ofstream f(path);
      f << header << (header.empty() ? "" : "\n1,2\n");
    }
    try {
      ProgressLog log(path, 1, lagrangian);
      ADD_FAILURE() << "no error for header '" << header << "'";
    } catch (const OutputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  };
  expect_error("Train/Epoch,Metrics/EvalRett", false, "column 'Metrics/EvalRett' is not one this build writes");
  expect_error("Train/Epoch,Lagrangian/Lambda", false, "column 'Lagrangian/Lambda' is not one this build writes");
  expect_error("Train/Epoch,Metrics/EvalRet,Train/Epoch", false, "column 'Train/Epoch' appears twice");
  expect_error("", true, "no header line");
  EXPECT_NO_THROW(ProgressLog(path, -1, false));  // a new run writes over it
  std::filesystem::remove_all(dir);
}

TEST(ProgressLog, ARowOfAnotherLengthIsRefused) {
  const std::string dir = test::temp_dir("progress_len");
  std::filesystem::create_directories(dir);
  ProgressLog log(dir + "/progress.csv", -1, false);
  EXPECT_THROW(log.append(numbered_row(progress_columns(false).size() - 1)), std::logic_error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ir2l::rl
