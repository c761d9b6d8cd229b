// One process at a time in a folder: an advisory lock (flock(2)) on the folder itself, held while
// the object lives and released by the kernel when the process ends, however it ends; no file is
// left behind. Two opens of the folder exclude each other even within one process. Where the
// filesystem cannot lock (flock fails other than with EWOULDBLOCK, as on some network
// filesystems), no lock is taken and the folder is used as before.
#pragma once

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <string>

namespace ir2l {

class DirLock {
 public:
  DirLock() = default;
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;
  ~DirLock() { release(); }

  // false when another open of `dir` holds its lock; true when this one now holds it, or when there
  // is nothing to lock (no such folder yet, or a filesystem without locks)
  bool try_lock(const std::string& dir) {
    release();
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return true;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
      fd_ = fd;
      return true;
    }
    const bool busy = errno == EWOULDBLOCK;
    ::close(fd);
    return !busy;
  }
  bool held() const { return fd_ >= 0; }
  void release() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_ = -1;
};

}  // namespace ir2l
