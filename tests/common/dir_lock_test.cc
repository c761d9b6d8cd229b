// common/dir_lock.h: two opens of one folder exclude each other (also within one process), the lock
// ends with its holder, a folder not there yet has nothing to lock, and no file is left behind.
#include "common/dir_lock.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

namespace ir2l {
namespace {

namespace fs = std::filesystem;

TEST(DirLock, OneHolderAtATimeAndNoFileLeft) {
  const fs::path dir = fs::temp_directory_path() / ("ir2l_dir_lock_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  {
    DirLock none;
    EXPECT_TRUE(none.try_lock(dir.string()));  // no folder yet
    EXPECT_FALSE(none.held());
  }
  fs::create_directories(dir);
  DirLock a, b;
  ASSERT_TRUE(a.try_lock(dir.string()));
  EXPECT_TRUE(a.held());
  EXPECT_FALSE(b.try_lock(dir.string()));
  EXPECT_FALSE(b.held());
  a.release();
  EXPECT_TRUE(b.try_lock(dir.string()));
  EXPECT_TRUE(b.held());
  {
    DirLock c;
    EXPECT_FALSE(c.try_lock(dir.string()));
  }
  b.release();
  {
    DirLock d;
    EXPECT_TRUE(d.try_lock(dir.string()));
    EXPECT_TRUE(d.held());
  }  // released with its holder
  EXPECT_TRUE(a.try_lock(dir.string()));
  a.release();
  EXPECT_TRUE(fs::is_empty(dir));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ir2l
