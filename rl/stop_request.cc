#include "rl/stop_request.h"

#include <atomic>

namespace ir2l::rl {
namespace {
// a lock-free atomic: storing to it is async-signal-safe
std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);
}  // namespace

void request_stop() { g_stop.store(true, std::memory_order_relaxed); }
bool stop_requested() { return g_stop.load(std::memory_order_relaxed); }
void clear_stop_request() { g_stop.store(false, std::memory_order_relaxed); }

}  // namespace ir2l::rl
