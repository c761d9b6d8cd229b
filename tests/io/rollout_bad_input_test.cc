// Bad input: an existing file without overwrite (never clobbered), an unwritable path, a file of
// another schema version or not a rollout at all: one-line errors naming the file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "io/h5.h"
#include "io/rollout_reader.h"
#include "tests/io/rollout_test_util.h"

namespace ir2l::io {
namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const RolloutError& e) {
    return e.what();
  }
  return "";
}

TEST(RolloutBadInput, ExistingFileIsNotClobbered) {
  const std::string path = testing::temp_path("exists.h5");
  { std::ofstream(path) << "precious"; }
  const auto params = testing::small_task();
  const std::string e = error_of([&] { RolloutWriter w(testing::writer_options(path, 4, params)); });
  EXPECT_NE(e.find(path + ": exists (pass --overwrite"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos);
  std::ifstream in(path);
  std::string text;
  in >> text;
  EXPECT_EQ(text, "precious");
  // with overwrite it is replaced
  RolloutWriterOptions o = testing::writer_options(path, 4, params);
  o.overwrite = true;
  {
    RolloutWriter w(o);
    testing::random_rollout(params, 4, 1, w, 3);
    w.finish();
  }
  EXPECT_EQ(open_rollout(path).num_transitions(), 12);
  std::filesystem::remove(path);
}

TEST(RolloutBadInput, UnwritablePath) {
  const std::string path = "/nonexistent-dir/ir2l/rollout.h5";
  const std::string e = error_of([&] { RolloutWriter w(testing::writer_options(path, 4, testing::small_task())); });
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_NE(e.find("cannot create"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos);
}

TEST(RolloutBadInput, BadOptions) {
  const std::string path = testing::temp_path("opts.h5");
  auto o = testing::writer_options(path, 4, testing::small_task());
  o.compress = 12;
  EXPECT_NE(error_of([&] { RolloutWriter w(o); }).find("--compress"), std::string::npos);
  o.compress = 0;
  o.flush_every = 0;
  EXPECT_NE(error_of([&] { RolloutWriter w(o); }).find("--flush-every"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(RolloutBadInput, SchemaVersionMismatch) {
  const std::string path = testing::temp_path("schema.h5");
  std::filesystem::remove(path);
  {
    const auto params = testing::small_task();
    RolloutWriter w(testing::writer_options(path, 4, params));
    testing::random_rollout(params, 4, 1, w, 2);
    w.finish();
  }
  {
    File f(path, FileMode::read_write);
    f.set_attribute("schema_version", int64_t{99});
  }
  const std::string e = error_of([&] { open_rollout(path); });
  EXPECT_EQ(e, path + ": rollout schema version 99, this build reads version 1");
  std::filesystem::remove(path);
}

TEST(RolloutBadInput, NotARolloutFile) {
  const std::string text = testing::temp_path("text.h5");
  { std::ofstream(text) << "not hdf5"; }
  EXPECT_NE(error_of([&] { open_rollout(text); }).find(text + ": not an HDF5 file"), std::string::npos);
  std::filesystem::remove(text);
  const std::string plain = testing::temp_path("plain.h5");
  std::filesystem::remove(plain);
  { File f(plain, FileMode::create_exclusive); }
  EXPECT_NE(error_of([&] { open_rollout(plain); }).find("not a rollout file"), std::string::npos);
  std::filesystem::remove(plain);
  EXPECT_NE(error_of([&] { open_rollout("/nonexistent/x.h5"); }).find("no such file"), std::string::npos);
}

TEST(H5Wrapper, ErrorsNameTheFile) {
  const std::string path = testing::temp_path("wrap.h5");
  std::filesystem::remove(path);
  File f(path, FileMode::create_exclusive);
  try {
    f.open_dataset("missing");
    FAIL();
  } catch (const H5Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": missing dataset 'missing'", 0), 0u) << e.what();
  }
  f.close();
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace ir2l::io
