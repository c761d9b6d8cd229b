#include "io/rollout_writer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "io/h5.h"
#include "io/rollout_schema.h"

namespace ir2l::io {
namespace {

constexpr size_t kObs = sim::kObsDim;
constexpr size_t kTile = 16;  // worlds per transpose tile

// one dataset and the rows staged for it in memory (row-major, memory type `mem`); the staging
// buffer grows without zero-filling and is reused across writes
struct Column {
  Dataset ds;
  hid_t mem = H5I_INVALID_HID;
  size_t row_bytes = 0;
  std::unique_ptr<uint8_t[]> buf;
  size_t capacity = 0, used = 0;
  hsize_t on_disk = 0;  // rows written (the extent)

  uint8_t* reserve_bytes(size_t extra) {
    if (used + extra > capacity) {
      const size_t cap = std::max(used + extra, capacity * 2);
      auto nb = std::make_unique_for_overwrite<uint8_t[]>(cap);
      if (used) std::memcpy(nb.get(), buf.get(), used);
      buf = std::move(nb);
      capacity = cap;
    }
    uint8_t* p = buf.get() + used;
    used += extra;
    return p;
  }
  template <typename T>
  T* grow(size_t rows) {
    return reinterpret_cast<T*>(reserve_bytes(rows * row_bytes));
  }
  template <typename T>
  void push(T v) {
    std::memcpy(reserve_bytes(sizeof(T)), &v, sizeof(T));
  }
  size_t staged_rows() const { return used / row_bytes; }
  // writes the staged rows at the end (extent = on_disk + staged); returns the bytes written
  size_t write() {
    const size_t n = staged_rows();
    if (n == 0) return 0;
    ds.set_rows(on_disk + n);
    ds.write_rows(on_disk, n, buf.get(), mem);
    on_disk += n;
    const size_t bytes = used;
    used = 0;
    return bytes;
  }
};

enum class SlotKind { begin, step, end };

// one batch step of the recorded worlds, compact ([feature][num_worlds])
struct Slot {
  SlotKind kind = SlotKind::step;
  bool flush = false, any_done = false, has_policy = false, has_instinct = false, has_modulation = false;
  std::vector<float> obs, terminal_obs, reward, cost, final_actions, policy_actions, instinct_actions, modulation;
  std::vector<uint8_t> done;
  std::vector<double> pose;  // [3][num_worlds]
};

size_t pow2_floor(size_t v) {
  size_t p = 1;
  while (p * 2 <= v) p *= 2;
  return p;
}

}  // namespace

struct RolloutWriter::Impl {
  RolloutWriterOptions opt;
  int m = 0;  // recorded worlds
  File file;
  Column observations, next_observations, actions, rewards, costs, terminals, timeouts, policy_actions,
      instinct_actions, modulation, final_actions, robot_pose, env_ids, episode_ids, steps;
  Column ep_id, ep_start, ep_length, ep_return, ep_cost_return, ep_seed, ep_env_id, ep_index, ep_timeout;
  std::vector<Column*> transition_columns, episode_columns;
  Handle bool_t;
  size_t stage_rows = 1 << 16;

  // queue
  std::vector<Slot> slots;
  size_t head = 0, tail = 0;  // consumed / published counts
  std::mutex mu;
  std::condition_variable not_empty, not_full;
  std::thread worker;
  std::atomic<bool> failed{false}, stop{false};
  std::exception_ptr error;

  // producer side
  std::vector<int32_t> producer_completed;
  int producer_active = 0;
  int64_t steps_since_flush = 0;
  bool begun = false, finished = false;
  std::atomic<int64_t> waits{0};

  // writer side
  std::vector<float> prev_obs;
  std::vector<double> prev_pose;
  std::vector<int32_t> step_in_ep, completed;
  std::vector<uint32_t> ep_local;
  std::vector<double> ret, cost_ret;
  std::vector<int64_t> start_row;
  std::vector<int> active;
  int64_t rows_total = 0, episodes_total = 0;
  std::atomic<int64_t> flushes{0}, committed_rows{0}, committed_eps{0};
  std::atomic<double> bytes{0}, busy{0};

  void create();
  void run();
  void process(Slot& s);
  void write_staged(bool all);
  void do_flush();
  Slot& acquire();
  void publish();
  void rethrow_if_failed() {
    if (failed.load()) {
      std::lock_guard<std::mutex> lock(mu);
      if (error) std::rethrow_exception(error);
    }
  }
};

void RolloutWriter::Impl::create() {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!opt.overwrite && fs::exists(opt.path, ec))
    throw RolloutError(opt.path + ": exists (pass --overwrite to replace it)");
  try {
    file = File(opt.path, opt.overwrite ? FileMode::create_truncate : FileMode::create_exclusive);
  } catch (const H5Error& e) {
    throw RolloutError(std::string(e.what()) + " (is the folder writable?)");
  }
  bool_t = bool_type(opt.path);
  const size_t per_flush = static_cast<size_t>(m) * static_cast<size_t>(opt.flush_every);
  auto make = [&](Group& g, Column& c, const std::string& name, hid_t file_type, hid_t mem, size_t elem_bytes,
                  std::vector<hsize_t> cols) {
    size_t row_elems = 1;
    for (hsize_t d : cols) row_elems *= d;
    c.row_bytes = row_elems * elem_bytes;
    DatasetOptions o;
    // about 1 MiB per chunk, no bigger than a flush interval's rows
    o.chunk_rows = std::clamp<size_t>(pow2_floor(std::min<size_t>((1u << 20) / c.row_bytes, per_flush)), 64, 1 << 16);
    o.deflate = opt.compress;
    // uncompressed: no chunk cache, so whole-chunk writes go straight from the staging buffer to
    // the file; compressed chunks need the cache to be filtered whole
    o.chunk_cache_bytes = opt.compress > 0 ? (32u << 20) : 0;
    c.ds = g.create_dataset(name, file_type, cols, o);
    c.mem = mem;
  };
  Group& root = file;
  const hid_t f32 = H5T_IEEE_F32LE, f64 = H5T_IEEE_F64LE, i32 = H5T_STD_I32LE, i64 = H5T_STD_I64LE;
  const hsize_t obs_dim = kObs;
  make(root, observations, "observations", f32, H5T_NATIVE_FLOAT, 4, {obs_dim});
  make(root, next_observations, "next_observations", f32, H5T_NATIVE_FLOAT, 4, {obs_dim});
  make(root, actions, "actions", f32, H5T_NATIVE_FLOAT, 4, {2});
  make(root, rewards, "rewards", f32, H5T_NATIVE_FLOAT, 4, {});
  make(root, costs, "costs", f32, H5T_NATIVE_FLOAT, 4, {});
  make(root, terminals, "terminals", bool_t.get(), bool_t.get(), 1, {});
  make(root, timeouts, "timeouts", bool_t.get(), bool_t.get(), 1, {});
  make(root, policy_actions, "policy_actions", f32, H5T_NATIVE_FLOAT, 4, {2});
  make(root, instinct_actions, "instinct_actions", f32, H5T_NATIVE_FLOAT, 4, {2});
  make(root, modulation, "modulation", f32, H5T_NATIVE_FLOAT, 4, {});
  make(root, final_actions, "final_actions", f32, H5T_NATIVE_FLOAT, 4, {2});
  make(root, robot_pose, "robot_pose", f64, H5T_NATIVE_DOUBLE, 8, {3});
  make(root, env_ids, "env_ids", i32, H5T_NATIVE_INT32, 4, {});
  make(root, episode_ids, "episode_ids", i64, H5T_NATIVE_INT64, 8, {});
  make(root, steps, "steps", i32, H5T_NATIVE_INT32, 4, {});
  transition_columns = {&observations,  &next_observations, &actions,        &rewards,          &costs,
                        &terminals,     &timeouts,          &policy_actions, &instinct_actions, &modulation,
                        &final_actions, &robot_pose,        &env_ids,        &episode_ids,      &steps};
  Group eps = file.create_group("episodes");
  make(eps, ep_id, "episode_id", i64, H5T_NATIVE_INT64, 8, {});
  make(eps, ep_start, "start", i64, H5T_NATIVE_INT64, 8, {});
  make(eps, ep_length, "length", i32, H5T_NATIVE_INT32, 4, {});
  make(eps, ep_return, "return", f64, H5T_NATIVE_DOUBLE, 8, {});
  make(eps, ep_cost_return, "cost_return", f64, H5T_NATIVE_DOUBLE, 8, {});
  make(eps, ep_seed, "seed", H5T_STD_U64LE, H5T_NATIVE_UINT64, 8, {});
  make(eps, ep_env_id, "env_id", i32, H5T_NATIVE_INT32, 4, {});
  make(eps, ep_index, "episode_index", H5T_STD_U32LE, H5T_NATIVE_UINT32, 4, {});
  make(eps, ep_timeout, "timeout", bool_t.get(), bool_t.get(), 1, {});
  episode_columns = {&ep_id,   &ep_start,  &ep_length, &ep_return, &ep_cost_return,
                     &ep_seed, &ep_env_id, &ep_index,  &ep_timeout};
  eps.set_attribute("description", std::string("one row per completed episode, in order of completion; rows of "
                                               "episode k: episode_ids == episode_id[k]"));

  file.set_attribute("schema_version", kRolloutSchemaVersion);
  file.set_attribute("config", opt.config_json);
  file.set_attribute("git_revision", opt.git_revision);
  file.set_attribute("observation_layout", observation_layout_json());
  file.set_attribute("num_worlds", static_cast<int64_t>(m));
  file.set_attribute("episode_length", static_cast<int64_t>(opt.episode_length));
  file.set_attribute("committed_transitions", int64_t{0});
  file.set_attribute("committed_episodes", int64_t{0});
  file.set_attribute("complete", int64_t{0});
  file.flush();
  file.start_swmr_write();
}

RolloutWriter::RolloutWriter(const RolloutWriterOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.opt = options;
  s.m = options.num_worlds;
  if (s.m <= 0 || options.stride < s.m) throw RolloutError(options.path + ": bad world count for the rollout writer");
  if (options.flush_every <= 0) throw RolloutError("--flush-every must be > 0");
  if (options.compress < 0 || options.compress > 9)
    throw RolloutError("--compress must be in 0..9 (got " + std::to_string(options.compress) + ")");
  s.create();
  const auto mm = static_cast<size_t>(s.m);
  s.slots.resize(static_cast<size_t>(std::max(1, options.queue_slots)));
  for (Slot& sl : s.slots) {
    sl.obs.resize(kObs * mm);
    sl.terminal_obs.resize(kObs * mm);
    sl.reward.resize(mm);
    sl.cost.resize(mm);
    sl.done.resize(mm);
    sl.final_actions.resize(2 * mm);
    sl.policy_actions.resize(2 * mm);
    sl.instinct_actions.resize(2 * mm);
    sl.modulation.resize(mm);
    sl.pose.resize(3 * mm);
  }
  s.producer_completed.assign(mm, 0);
  s.producer_active = s.m;
  s.prev_obs.resize(kObs * mm);
  s.prev_pose.resize(3 * mm);
  s.step_in_ep.assign(mm, 0);
  s.completed.assign(mm, 0);
  s.ep_local.assign(mm, 0);
  s.ret.assign(mm, 0);
  s.cost_ret.assign(mm, 0);
  s.start_row.assign(mm, -1);
  s.active.reserve(mm);
  s.worker = std::thread([&s] { s.run(); });
}

RolloutWriter::~RolloutWriter() {
  Impl& s = *impl_;
  if (s.worker.joinable()) {
    {
      std::lock_guard<std::mutex> lock(s.mu);
      s.stop = true;
    }
    s.not_empty.notify_all();
    s.worker.join();
  }
  // close every object, then the file (its committed part stays; `complete` stays 0)
  for (Column* c : s.transition_columns) c->ds = Dataset();
  for (Column* c : s.episode_columns) c->ds = Dataset();
  s.bool_t.reset();
  try {
    s.file.close();
  } catch (const std::exception&) {
  }
}

Slot& RolloutWriter::Impl::acquire() {
  std::unique_lock<std::mutex> lock(mu);
  if (tail - head >= slots.size()) {
    waits.fetch_add(1, std::memory_order_relaxed);
    not_full.wait(lock, [&] { return tail - head < slots.size(); });
  }
  return slots[tail % slots.size()];
}

void RolloutWriter::Impl::publish() {
  {
    std::lock_guard<std::mutex> lock(mu);
    ++tail;
  }
  not_empty.notify_one();
}

void RolloutWriter::begin(const float* obs, const double* x, const double* y, const double* yaw) {
  Impl& s = *impl_;
  if (s.begun) throw std::logic_error("RolloutWriter::begin called twice");
  s.begun = true;
  Slot& sl = s.acquire();
  const auto mm = static_cast<size_t>(s.m), stride = static_cast<size_t>(s.opt.stride);
  sl.kind = SlotKind::begin;
  sl.flush = false;
  for (size_t f = 0; f < kObs; ++f) std::memcpy(&sl.obs[f * mm], obs + f * stride, mm * sizeof(float));
  std::memcpy(&sl.pose[0], x, mm * sizeof(double));
  std::memcpy(&sl.pose[mm], y, mm * sizeof(double));
  std::memcpy(&sl.pose[2 * mm], yaw, mm * sizeof(double));
  s.publish();
}

void RolloutWriter::record(const StepRecord& r) {
  Impl& s = *impl_;
  if (!s.begun) throw std::logic_error("RolloutWriter::record before begin");
  s.rethrow_if_failed();
  Slot& sl = s.acquire();
  const auto mm = static_cast<size_t>(s.m), stride = static_cast<size_t>(s.opt.stride);
  const size_t row = mm * sizeof(float);
  sl.kind = SlotKind::step;
  for (size_t f = 0; f < kObs; ++f) std::memcpy(&sl.obs[f * mm], r.obs + f * stride, row);
  std::memcpy(sl.reward.data(), r.reward, row);
  std::memcpy(sl.cost.data(), r.cost, row);
  std::memcpy(sl.done.data(), r.done, mm);
  sl.any_done = false;
  for (size_t w = 0; w < mm; ++w) {
    if (!r.done[w]) continue;
    sl.any_done = true;
    if (++s.producer_completed[w] == s.opt.max_episodes) --s.producer_active;
  }
  if (sl.any_done) {
    if (!r.terminal_obs) throw std::invalid_argument("RolloutWriter::record: terminal_obs is required");
    for (size_t f = 0; f < kObs; ++f) std::memcpy(&sl.terminal_obs[f * mm], r.terminal_obs + f * stride, row);
  }
  for (size_t k = 0; k < 2; ++k) std::memcpy(&sl.final_actions[k * mm], r.final_actions + k * stride, row);
  sl.has_policy = r.policy_actions != nullptr;
  if (sl.has_policy)
    for (size_t k = 0; k < 2; ++k) std::memcpy(&sl.policy_actions[k * mm], r.policy_actions + k * stride, row);
  sl.has_instinct = r.instinct_actions != nullptr;
  if (sl.has_instinct)
    for (size_t k = 0; k < 2; ++k) std::memcpy(&sl.instinct_actions[k * mm], r.instinct_actions + k * stride, row);
  sl.has_modulation = r.modulation != nullptr;
  if (sl.has_modulation) std::memcpy(sl.modulation.data(), r.modulation, row);
  std::memcpy(&sl.pose[0], r.x, mm * sizeof(double));
  std::memcpy(&sl.pose[mm], r.y, mm * sizeof(double));
  std::memcpy(&sl.pose[2 * mm], r.yaw, mm * sizeof(double));
  sl.flush = ++s.steps_since_flush >= s.opt.flush_every;
  if (sl.flush) s.steps_since_flush = 0;
  s.publish();
}

void RolloutWriter::finish() {
  Impl& s = *impl_;
  if (s.finished) return;
  s.finished = true;
  Slot& sl = s.acquire();
  sl.kind = SlotKind::end;
  sl.flush = true;
  s.publish();
  s.worker.join();
  s.rethrow_if_failed();
  for (Column* c : s.transition_columns) c->ds = Dataset();
  for (Column* c : s.episode_columns) c->ds = Dataset();
  s.bool_t.reset();
  s.file.close();
  // outside SWMR mode: mark the file complete
  File f(s.opt.path, FileMode::read_write);
  f.set_attribute("complete", int64_t{1});
  f.close();
}

bool RolloutWriter::episodes_done() const { return impl_->opt.max_episodes > 0 && impl_->producer_active == 0; }
int64_t RolloutWriter::flushes() const { return impl_->flushes.load(); }
int64_t RolloutWriter::committed_transitions() const { return impl_->committed_rows.load(); }
int64_t RolloutWriter::committed_episodes() const { return impl_->committed_eps.load(); }
double RolloutWriter::bytes_written() const { return impl_->bytes.load(); }
double RolloutWriter::writer_seconds() const { return impl_->busy.load(); }
int64_t RolloutWriter::producer_waits() const { return impl_->waits.load(); }

// ---- the writer thread -----------------------------------------------------------------------------

void RolloutWriter::Impl::run() {
  for (;;) {
    Slot* sl = nullptr;
    {
      std::unique_lock<std::mutex> lock(mu);
      not_empty.wait(lock, [&] { return head < tail || stop.load(); });
      if (head == tail) return;  // stop requested and nothing queued
      if (stop.load()) return;   // abandoned: keep only what was flushed
      sl = &slots[head % slots.size()];
    }
    const auto t0 = std::chrono::steady_clock::now();
    bool end = false;
    if (!failed.load()) {
      try {
        end = sl->kind == SlotKind::end;
        if (!end) process(*sl);
        if (sl->flush) do_flush();
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        error = std::current_exception();
        failed = true;
      }
    } else {
      end = sl->kind == SlotKind::end;
    }
    busy.store(busy.load() + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    {
      std::lock_guard<std::mutex> lock(mu);
      ++head;
    }
    not_full.notify_one();
    if (end) return;
  }
}

void RolloutWriter::Impl::process(Slot& s) {
  const auto mm = static_cast<size_t>(m);
  if (s.kind == SlotKind::begin) {
    std::swap(prev_obs, s.obs);
    std::swap(prev_pose, s.pose);
    return;
  }
  active.clear();
  for (int w = 0; w < m; ++w)
    if (opt.max_episodes <= 0 || completed[static_cast<size_t>(w)] < opt.max_episodes) active.push_back(w);
  const size_t n = active.size();
  if (n > 0) {
    // observations / next_observations: transpose [92][m] into [n][92] through 16-world tiles
    // (gather 16 contiguous floats per feature, patch the ended episodes' rows with their terminal
    // observation, then write whole rows): every store is sequential
    float* o = observations.grow<float>(n);
    float* no = next_observations.grow<float>(n);
    alignas(64) float tile_o[kObs][kTile], tile_n[kObs][kTile];
    for (size_t r0 = 0; r0 < n; r0 += kTile) {
      const size_t nr = std::min(kTile, n - r0);
      const auto w0 = static_cast<size_t>(active[r0]);
      const bool contiguous = static_cast<size_t>(active[r0 + nr - 1]) - w0 == nr - 1;
      for (size_t f = 0; f < kObs; ++f) {
        const float* src_prev = &prev_obs[f * mm];
        const float* src_next = &s.obs[f * mm];
        if (contiguous) {
          std::memcpy(tile_o[f], src_prev + w0, nr * sizeof(float));
          std::memcpy(tile_n[f], src_next + w0, nr * sizeof(float));
        } else {
          for (size_t i = 0; i < nr; ++i) {
            const auto w = static_cast<size_t>(active[r0 + i]);
            tile_o[f][i] = src_prev[w];
            tile_n[f][i] = src_next[w];
          }
        }
      }
      if (s.any_done)
        for (size_t i = 0; i < nr; ++i) {
          const auto w = static_cast<size_t>(active[r0 + i]);
          if (!s.done[w]) continue;
          for (size_t f = 0; f < kObs; ++f) tile_n[f][i] = s.terminal_obs[f * mm + w];
        }
      for (size_t i = 0; i < nr; ++i) {
        float* orow = o + (r0 + i) * kObs;
        float* nrow = no + (r0 + i) * kObs;
        for (size_t f = 0; f < kObs; ++f) {
          orow[f] = tile_o[f][i];
          nrow[f] = tile_n[f][i];
        }
      }
    }
    float* a = actions.grow<float>(n);
    float* fa = final_actions.grow<float>(n);
    float* pa = policy_actions.grow<float>(n);
    float* ia = instinct_actions.grow<float>(n);
    float* mo = modulation.grow<float>(n);
    float* re = rewards.grow<float>(n);
    float* co = costs.grow<float>(n);
    uint8_t* te = terminals.grow<uint8_t>(n);
    uint8_t* to = timeouts.grow<uint8_t>(n);
    double* po = robot_pose.grow<double>(n);
    int32_t* ei = env_ids.grow<int32_t>(n);
    int64_t* ep = episode_ids.grow<int64_t>(n);
    int32_t* st = steps.grow<int32_t>(n);
    for (size_t r = 0; r < n; ++r) {
      const auto w = static_cast<size_t>(active[r]);
      for (size_t k = 0; k < 2; ++k) {
        const float fin = s.final_actions[k * mm + w];
        a[2 * r + k] = fin;
        fa[2 * r + k] = fin;
        pa[2 * r + k] = s.has_policy ? s.policy_actions[k * mm + w] : fin;
        ia[2 * r + k] = s.has_instinct ? s.instinct_actions[k * mm + w] : 0.0f;
      }
      mo[r] = s.has_modulation ? s.modulation[w] : 1.0f;
      re[r] = s.reward[w];
      co[r] = s.cost[w];
      const bool d = s.done[w] != 0;
      const int32_t t = step_in_ep[w];
      const bool timeout = d && t + 1 >= opt.episode_length;
      te[r] = d;
      to[r] = timeout;
      for (size_t k = 0; k < 3; ++k) po[3 * r + k] = prev_pose[k * mm + w];
      ei[r] = static_cast<int32_t>(w);
      const int64_t id = static_cast<int64_t>(ep_local[w]) * m + static_cast<int64_t>(w);
      ep[r] = id;
      st[r] = t;
      if (t == 0) start_row[w] = rows_total + static_cast<int64_t>(r);
      ret[w] += s.reward[w];
      cost_ret[w] += s.cost[w];
      step_in_ep[w] = t + 1;
      if (d) {
        ep_id.push<int64_t>(id);
        ep_start.push<int64_t>(start_row[w]);
        ep_length.push<int32_t>(t + 1);
        ep_return.push<double>(ret[w]);
        ep_cost_return.push<double>(cost_ret[w]);
        ep_seed.push<uint64_t>(opt.seed);
        ep_env_id.push<int32_t>(static_cast<int32_t>(w));
        ep_index.push<uint32_t>(ep_local[w]);
        ep_timeout.push<uint8_t>(timeout);
        ++episodes_total;
        ++completed[w];
        ++ep_local[w];
        step_in_ep[w] = 0;
        ret[w] = 0;
        cost_ret[w] = 0;
      }
    }
    rows_total += static_cast<int64_t>(n);
  }
  std::swap(prev_obs, s.obs);
  std::swap(prev_pose, s.pose);
  if (observations.staged_rows() >= stage_rows) write_staged(false);
}

void RolloutWriter::Impl::write_staged(bool all) {
  double b = 0;
  for (Column* c : transition_columns) b += static_cast<double>(c->write());
  if (all)
    for (Column* c : episode_columns) b += static_cast<double>(c->write());
  bytes.store(bytes.load() + b);
}

void RolloutWriter::Impl::do_flush() {
  // two phases: (1) the rows and the extents that cover them reach the file; (2) only then the
  // counts that make them visible. One H5Fflush writes dirty metadata in no particular order across
  // objects, so with a single flush a kill mid-flush could leave the new committed_transitions on
  // disk before some dataset's new extent (seen in the crash test).
  write_staged(true);
  file.flush();
  file.set_attribute("committed_transitions", rows_total);
  file.set_attribute("committed_episodes", episodes_total);
  file.flush();
  committed_rows = rows_total;
  committed_eps = episodes_total;
  flushes.fetch_add(1);
}

}  // namespace ir2l::io
