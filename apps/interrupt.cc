#include "apps/interrupt.h"

#include <unistd.h>

#include <csignal>
#include <cstring>

#include "rl/stop_request.h"

namespace ir2l::apps {
namespace {

void on_interrupt(int) {
  rl::request_stop();
  // write(2) is async-signal-safe, printf is not
  static const char kMessage[] =
      "\nir2l: interrupted: stopping after the update in progress (the closing line says how to continue); interrupt "
      "again to stop at once\n";
  const ssize_t written = ::write(STDERR_FILENO, kMessage, sizeof kMessage - 1);
  (void)written;
}

}  // namespace

void stop_on_interrupt() {
  const int signals[] = {SIGINT, SIGTERM};
  for (const int sig : signals) {
    struct sigaction old;
    if (sigaction(sig, nullptr, &old) != 0 || old.sa_handler == SIG_IGN) continue;
    struct sigaction sa;
    std::memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_interrupt;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND | SA_RESTART;  // once: the next signal takes the default action
    sigaction(sig, &sa, nullptr);
  }
}

}  // namespace ir2l::apps
