// ir2l._core: the batch simulator (sim::BatchEnv) for Python. One class, Core: N worlds of one task,
// with the three auto-reset conventions of Gymnasium's vector API done here, in C++, with the GIL
// released. Arrays handed to Python are fresh, world-major (N, 92) float32 (the transpose from the
// simulator's feature-major buffer happens here, once per step) and never written again; the
// feature-major buffer itself is available as a read-only view that the next step overwrites.
//
// Episode ends: the simulator ends an episode when it reaches num_steps (a time limit: truncated)
// or when a goal re-spawn fails (terminated); docs/MODEL.md §1.1.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <Python.h>
#include <omp.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/aligned.h"
#include "sim/batch_env.h"
#include "sim/observation_layout.h"
#include "sim/task_params.h"
#include "sim/task_preset.h"

namespace nb = nanobind;

namespace ir2l::python {
namespace {

constexpr int kD = sim::kObsDim;

enum class Autoreset { next_step, same_step, disabled };

Autoreset parse_autoreset(const std::string& s) {
  if (s == "next_step") return Autoreset::next_step;
  if (s == "same_step") return Autoreset::same_step;
  if (s == "disabled") return Autoreset::disabled;
  throw std::invalid_argument("unknown autoreset_mode '" + s + "' (expected next_step, same_step or disabled)");
}

// a fresh numpy array of `n` elements of T that owns its memory
template <class T>
struct Fresh {
  // zeroed: the memory starts as zeros (else uninitialised: the caller writes every element)
  explicit Fresh(size_t n, bool zeroed = false) : data(zeroed ? new T[n > 0 ? n : 1]() : new T[n > 0 ? n : 1]) {}
  ~Fresh() { delete[] data; }
  Fresh(const Fresh&) = delete;
  Fresh& operator=(const Fresh&) = delete;
  // hands the memory to numpy (call with the GIL held)
  nb::ndarray<nb::numpy, T> release(std::initializer_list<size_t> shape) {
    T* p = data;
    data = nullptr;
    nb::capsule owner(p, [](void* q) noexcept { delete[] static_cast<T*>(q); });
    return nb::ndarray<nb::numpy, T>(p, shape, owner);
  }
  T* data;
};

// one call at a time on a Core: step / reset / close from two Python threads at once would race on
// the simulator's buffers (the GIL is released inside), so the second one raises instead
class Busy {
 public:
  explicit Busy(std::atomic<bool>& flag) : flag_(flag) {
    if (flag_.exchange(true))
      throw std::runtime_error("another thread is inside step() or reset() of this environment");
  }
  ~Busy() { flag_.store(false); }
  Busy(const Busy&) = delete;
  Busy& operator=(const Busy&) = delete;

 private:
  std::atomic<bool>& flag_;
};

class Core {
 public:
  Core(const std::string& task, int num_worlds, uint64_t seed, std::optional<int> max_episode_steps,
       std::optional<std::string> preset, int num_threads, int first_world, const std::string& autoreset,
       const std::string& mode)
      : autoreset_(parse_autoreset(autoreset)), seed_(seed) {
    sim::Task t;
    if (!sim::parse_task(task, &t))
      throw std::invalid_argument("unknown task '" + task + "' (expected goal, buttons or push)");
    if (preset) {
      params_ = sim::load_task_preset(*preset);  // PresetError: "<file>:<line>: ..."
      if (params_.task != t)
        throw std::invalid_argument("preset " + *preset + " is task " + sim::task_name(params_.task) + ", not " + task);
    } else {
      params_ = sim::default_task_params(t);
    }
    if (max_episode_steps) {
      if (*max_episode_steps < 1)
        throw std::invalid_argument("max_episode_steps must be >= 1 (got " + std::to_string(*max_episode_steps) + ")");
      params_.num_steps = *max_episode_steps;
    }
    if (num_worlds < 1) throw std::invalid_argument("num_envs must be >= 1 (got " + std::to_string(num_worlds) + ")");
    if (num_threads < 0)
      throw std::invalid_argument("num_threads must be >= 0 (got " + std::to_string(num_threads) + ")");
    if (mode != "fast" && mode != "plain")
      throw std::invalid_argument("unknown step mode '" + mode + "' (expected fast or plain)");
    options_.num_threads = num_threads;
    options_.mode = mode == "plain" ? sim::StepMode::plain : sim::StepMode::fast;
    options_.first_world = first_world;
    env_ = std::make_unique<sim::BatchEnv>(params_, num_worlds, seed_, options_);
    n_ = num_worlds;
    stride_ = env_->stride();
    const auto s = static_cast<size_t>(stride_);
    obs_fm_.assign(kD * s, 0.0f);
    term_fm_.assign(kD * s, 0.0f);
    actions_fm_.assign(2 * s, 0.0f);
    reward_.assign(s, 0.0f);
    cost_.assign(s, 0.0f);
    done_.assign(s, 0);
    steps_before_.assign(s, 0);
    pending_.assign(static_cast<size_t>(n_), 0);
    pending_episode_.assign(static_cast<size_t>(n_), 0);
    first_obs_.assign(static_cast<size_t>(n_) * kD, 0.0f);
  }

  int num_worlds() const { return n_; }
  int num_steps() const { return params_.num_steps; }
  uint64_t seed() const { return seed_; }
  std::string task() const { return sim::task_name(params_.task); }
  bool closed() const { return env_ == nullptr; }
  bool last_step_held_gil() const { return last_step_held_gil_; }
  std::string task_preset_text() const { return sim::task_preset_text(params_); }
  void close() {
    Busy busy(busy_);
    env_.reset();
  }

  // Starts new episodes and returns the observations (N, 92). seed: every world restarts at
  // episode 0 of that seed. Without: the first call starts episode 0 of the constructor's seed,
  // later calls the next episode of each world (a world whose episode ended and that the simulator
  // already reset keeps that new episode). mask (N,) uint8: only those worlds (no seed then).
  nb::ndarray<nb::numpy, float> reset(std::optional<uint64_t> seed,
                                      std::optional<nb::ndarray<const uint8_t, nb::ndim<1>, nb::c_contig>> mask) {
    Busy busy(busy_);
    check_open();
    const uint8_t* m = nullptr;
    if (mask) {
      if (mask->shape(0) != static_cast<size_t>(n_))
        throw std::invalid_argument("reset_mask must have shape (" + std::to_string(n_) + ",), got (" +
                                    std::to_string(mask->shape(0)) + ",)");
      if (seed) throw std::invalid_argument("reset with both a seed and a reset_mask is not supported");
      if (!started_) throw std::invalid_argument("the first reset must reset every world (no reset_mask)");
      m = mask->data();
    }
    Fresh<float> obs(static_cast<size_t>(n_) * kD);
    {
      nb::gil_scoped_release release;
      if (seed) {
        seed_ = *seed;
        env_ = std::make_unique<sim::BatchEnv>(params_, n_, seed_, options_);
        env_->reset(obs_fm_.data());
        std::fill(pending_.begin(), pending_.end(), 0);
      } else if (!started_) {
        env_->reset(obs_fm_.data());
        std::fill(pending_.begin(), pending_.end(), 0);
      } else {
        for (int w = 0; w < n_; ++w) {
          const auto i = static_cast<size_t>(w);
          if (m && !m[i]) continue;
          if (pending_[i])
            pending_[i] = 0;  // the simulator already started its next episode
          else
            env_->reset_world(w, env_->state().episode[i] + 1);
        }
        env_->observe(obs_fm_.data());
      }
      started_ = true;
      to_world_major(obs_fm_.data(), obs.data);
    }
    return obs.release({static_cast<size_t>(n_), static_cast<size_t>(kD)});
  }

  // One step of every world. actions: (N, 2) float32, C-contiguous. Returns (obs, reward, cost,
  // terminated, truncated, final_obs, cost_mask): final_obs (N, 92) (rows of ended episodes; the
  // others zero) in same_step mode when some episode ended, else None; cost_mask (N,) bool: false
  // for worlds that only reset this step (next_step mode), else None (all true).
  nb::tuple step(nb::ndarray<const float, nb::ndim<2>, nb::c_contig, nb::device::cpu> actions) {
    Busy busy(busy_);
    check_open();
    if (!started_) throw std::invalid_argument("step before reset: call reset() first");
    if (actions.shape(0) != static_cast<size_t>(n_) || actions.shape(1) != 2)
      throw std::invalid_argument("actions must have shape (" + std::to_string(n_) + ", 2), got (" +
                                  std::to_string(actions.shape(0)) + ", " + std::to_string(actions.shape(1)) + ")");
    if (autoreset_ == Autoreset::disabled)
      for (int w = 0; w < n_; ++w)
        if (pending_[static_cast<size_t>(w)])
          throw std::invalid_argument("world " + std::to_string(w) +
                                      ": its episode ended; reset it first (autoreset_mode disabled: "
                                      "reset(options={'reset_mask': terminated | truncated}))");
    const auto n = static_cast<size_t>(n_);
    const auto s = static_cast<size_t>(stride_);
    Fresh<float> obs(n * kD);
    Fresh<double> reward(n), cost(n);
    Fresh<bool> terminated(n), truncated(n), cost_mask(n);
    std::unique_ptr<Fresh<float>> final_obs;
    bool any_done = false, any_masked = false;
    int bad_world = -1;
    {
      nb::gil_scoped_release release;
      last_step_held_gil_ = PyGILState_Check() != 0;
      const float* a = actions.data();
      for (size_t w = 0; w < n; ++w) {
        const float u0 = a[2 * w], u1 = a[2 * w + 1];
        if (std::isnan(u0) || std::isnan(u1)) {
          bad_world = static_cast<int>(w);
          break;
        }
        actions_fm_[w] = u0;
        actions_fm_[s + w] = u1;
      }
      if (bad_world < 0) {
        std::memcpy(steps_before_.data(), env_->state().steps.data(), n * sizeof(int32_t));
        env_->step(actions_fm_.data(),
                   {obs_fm_.data(), reward_.data(), cost_.data(), done_.data(), term_fm_.data(), nullptr});
        to_world_major(obs_fm_.data(), obs.data);
        for (size_t w = 0; w < n; ++w) {
          const bool done = done_[w] != 0;
          const bool trunc = done && steps_before_[w] + 1 >= params_.num_steps;
          reward.data[w] = reward_[w];
          cost.data[w] = cost_[w];
          terminated.data[w] = done && !trunc;
          truncated.data[w] = trunc;
          cost_mask.data[w] = true;
          any_done |= done;
        }
        if (autoreset_ == Autoreset::same_step) {
          if (any_done) {
            final_obs = std::make_unique<Fresh<float>>(n * kD, true);
            for (size_t w = 0; w < n; ++w)
              if (done_[w]) column(term_fm_.data(), w, final_obs->data + w * kD);
          }
        } else {
          for (size_t w = 0; w < n; ++w) {
            float* row = obs.data + w * kD;
            if (pending_[w]) {
              // next_step: this world only starts the episode the simulator began last step; undo
              // the step it just took (the same layout again) and hand out that first observation
              env_->reset_world(static_cast<int>(w), pending_episode_[w]);
              std::memcpy(row, first_obs_.data() + w * kD, kD * sizeof(float));
              reward.data[w] = cost.data[w] = 0;
              terminated.data[w] = truncated.data[w] = false;
              cost_mask.data[w] = false;
              pending_[w] = 0;
              any_masked = true;
            } else if (done_[w]) {
              // the last observation of the ended episode now; the new episode's first one next step
              std::memcpy(first_obs_.data() + w * kD, row, kD * sizeof(float));
              column(term_fm_.data(), w, row);
              pending_[w] = 1;
              pending_episode_[w] = env_->state().episode[w];
            }
          }
        }
      }
    }
    if (bad_world >= 0) throw std::invalid_argument("actions[" + std::to_string(bad_world) + "] is NaN");
    const std::initializer_list<size_t> vec{n};
    nb::object fin = nb::none(), mask = nb::none();
    if (final_obs) fin = nb::cast(final_obs->release({n, static_cast<size_t>(kD)}));
    if (any_masked) mask = nb::cast(cost_mask.release(vec));
    return nb::make_tuple(obs.release({n, static_cast<size_t>(kD)}), reward.release(vec), cost.release(vec),
                          terminated.release(vec), truncated.release(vec), fin, mask);
  }

  // the simulator's own observation buffer, feature-major (92, N) with row stride `stride`:
  // zero-copy, read-only, overwritten by every step and reset. Rows of worlds whose episode ended
  // hold the new episode's first observation (the simulator's auto-reset).
  nb::ndarray<nb::numpy, const float, nb::ndim<2>> obs_feature_major() {
    check_open();
    const size_t shape[2] = {static_cast<size_t>(kD), static_cast<size_t>(n_)};
    const int64_t strides[2] = {stride_, 1};
    return nb::ndarray<nb::numpy, const float, nb::ndim<2>>(obs_fm_.data(), 2, shape, nb::find(this), strides);
  }

  // per-world counters (N,): env steps into the current episode, and its episode index
  nb::ndarray<nb::numpy, int32_t> episode_steps() {
    check_open();
    Fresh<int32_t> a(static_cast<size_t>(n_));
    for (int w = 0; w < n_; ++w) a.data[w] = env_->state().steps[static_cast<size_t>(w)];
    return a.release({static_cast<size_t>(n_)});
  }
  nb::ndarray<nb::numpy, uint32_t> episode_index() {
    check_open();
    Fresh<uint32_t> a(static_cast<size_t>(n_));
    for (int w = 0; w < n_; ++w) a.data[w] = env_->state().episode[static_cast<size_t>(w)];
    return a.release({static_cast<size_t>(n_)});
  }

 private:
  void check_open() const {
    if (!env_) throw std::invalid_argument("the environment is closed");
  }
  // column w of a feature-major buffer into a row of 92
  void column(const float* fm, size_t w, float* row) const {
    const auto s = static_cast<size_t>(stride_);
    for (int f = 0; f < kD; ++f) row[f] = fm[static_cast<size_t>(f) * s + w];
  }
  // (92, stride) feature-major -> (N, 92) world-major, in tiles of 16 worlds: each tile is
  // gathered in L1 (one cache line per feature row) and written out as one contiguous block
  void to_world_major(const float* fm, float* out) const {
    const int n = n_;
    const auto s = static_cast<size_t>(stride_);
    const int tiles = (n + 15) / 16;
    const int threads = options_.num_threads > 0 ? options_.num_threads : omp_get_max_threads();
#pragma omp parallel for schedule(static) num_threads(threads) if (n >= 1024)
    for (int t = 0; t < tiles; ++t) {
      const auto w0 = static_cast<size_t>(t) * 16;
      const size_t count = std::min<size_t>(16, static_cast<size_t>(n) - w0);
      alignas(64) float tile[16 * kD];
      for (int f = 0; f < kD; ++f) {
        const float* src = fm + static_cast<size_t>(f) * s + w0;
        for (size_t i = 0; i < 16; ++i) tile[i * kD + static_cast<size_t>(f)] = src[i];  // padding lanes exist
      }
      std::memcpy(out + w0 * kD, tile, count * kD * sizeof(float));
    }
  }

  Autoreset autoreset_;
  uint64_t seed_;
  sim::TaskParams params_;
  sim::BatchEnvOptions options_;
  std::unique_ptr<sim::BatchEnv> env_;
  int n_ = 0, stride_ = 0;
  bool started_ = false, last_step_held_gil_ = true;
  std::atomic<bool> busy_{false};
  AlignedVector<float> obs_fm_, term_fm_, actions_fm_, reward_, cost_;
  std::vector<uint8_t> done_;
  std::vector<int32_t> steps_before_;
  std::vector<uint8_t> pending_;           // episode ended, the simulator already began the next one
  std::vector<uint32_t> pending_episode_;  // that next episode's index
  std::vector<float> first_obs_;           // (N, 92): its first observation
};

nb::list observation_layout() {
  nb::list out;
  for (const auto& f : sim::kObsLayout) out.append(nb::make_tuple(f.name, f.offset, f.size));
  return out;
}

}  // namespace
}  // namespace ir2l::python

NB_MODULE(_core, m) {
  using ir2l::python::Core;
  m.doc() = "ir2l's batch simulator (sim::BatchEnv); use ir2l.VectorEnv / ir2l.Env";
  m.attr("OBS_DIM") = ir2l::sim::kObsDim;
  m.def("observation_layout", &ir2l::python::observation_layout,
        "the observation's fields as (name, offset, size) tuples (docs/MODEL.md §2)");
  nb::register_exception_translator([](const std::exception_ptr& p, void*) {
    try {
      std::rethrow_exception(p);
    } catch (const ir2l::sim::PresetError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  nb::class_<Core>(m, "Core")
      .def(nb::init<const std::string&, int, uint64_t, std::optional<int>, std::optional<std::string>, int, int,
                    const std::string&, const std::string&>(),
           nb::arg("task"), nb::arg("num_worlds"), nb::arg("seed"), nb::arg("max_episode_steps").none(),
           nb::arg("preset").none(), nb::arg("num_threads"), nb::arg("first_world"), nb::arg("autoreset"),
           nb::arg("mode"))
      .def("reset", &Core::reset, nb::arg("seed").none(), nb::arg("mask").none())
      .def("step", &Core::step, nb::arg("actions"))
      .def("close", &Core::close)
      .def("obs_feature_major", &Core::obs_feature_major)
      .def("episode_steps", &Core::episode_steps)
      .def("episode_index", &Core::episode_index)
      .def_prop_ro("num_worlds", &Core::num_worlds)
      .def_prop_ro("num_steps", &Core::num_steps)
      .def_prop_ro("seed", &Core::seed)
      .def_prop_ro("task", &Core::task)
      .def_prop_ro("closed", &Core::closed)
      .def_prop_ro("last_step_held_gil", &Core::last_step_held_gil)
      .def("task_preset_text", &Core::task_preset_text);
}
