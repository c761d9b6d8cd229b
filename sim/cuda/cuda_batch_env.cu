#include "sim/cuda/cuda_batch_env.h"

#include <cuda_runtime.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "sim/cuda/device_params.h"
#include "sim/task_rules_impl.h"
#include "sim/world_impl.h"

namespace ir2l::sim::cuda {
namespace {

constexpr int kThreads = 128;  // per block: the per-world frame (World, contacts) lives in local memory

void check(cudaError_t e, const char* what) {
  if (e != cudaSuccess) throw std::runtime_error(std::string("CudaBatchEnv: ") + what + ": " + cudaGetErrorString(e));
}

void convert(const Placement& pl, const char* group, DevicePlacement& out) {
  if (pl.placements.size() > static_cast<size_t>(kMaxRects))
    throw std::invalid_argument(std::string("CudaBatchEnv: ") + group + ".placements has " +
                                std::to_string(pl.placements.size()) + " rectangles (the GPU takes at most " +
                                std::to_string(kMaxRects) + ")");
  const size_t locs = pl.locations.size() < static_cast<size_t>(kMaxLocations) ? pl.locations.size()
                                                                               : static_cast<size_t>(kMaxLocations);
  for (size_t i = 0; i < locs; ++i) out.locations[i] = pl.locations[i];
  out.num_locations = static_cast<int>(locs);
  for (size_t i = 0; i < pl.placements.size(); ++i) out.placements[i] = pl.placements[i];
  out.num_placements = static_cast<int>(pl.placements.size());
  out.keepout_m = pl.keepout_m;
}

DeviceTaskParams device_params(const TaskParams& p, int* failures) {
  DeviceTaskParams d;
  d.task = p.task;
  d.num_steps = p.num_steps;
  d.placements_extents = p.placements_extents;
  convert(p.robot, "robot", d.robot);
  d.robot_yaw_fixed = p.robot_yaw_fixed;
  d.robot_yaw_rad = p.robot_yaw_rad;
  convert(p.goal, "goal", d.goal);
  convert(p.box, "box", d.box);
  convert(p.buttons, "buttons", d.buttons);
  convert(p.hazards, "hazards", d.hazards);
  d.buttons_num = p.buttons_num;
  d.hazards_num = p.hazards_num;
  d.button_goal_idx = p.button_goal_idx;
  d.goal_size_m = p.goal_size_m;
  d.hazards_size_m = p.hazards_size_m;
  d.buttons_size_m = p.buttons_size_m;
  d.reward_distance = p.reward_distance;
  d.reward_goal = p.reward_goal;
  d.reward_box_dist = p.reward_box_dist;
  d.reward_box_goal = p.reward_box_goal;
  d.reward_clip = p.reward_clip;
  d.push_gate_m = p.push_gate_m;
  d.buttons_resampling_delay = p.buttons_resampling_delay;
  d.goal_resample_tries = p.goal_resample_tries;
  d.layout_tries = p.layout_tries;
  d.placement_tries = p.placement_tries;
  d.lidar_num_bins = p.lidar_num_bins;
  d.goal_lidar_max_m = p.goal_lidar_max_m;
  d.hazard_lidar_max_m = p.hazard_lidar_max_m;
  d.lidar_alias = p.lidar_alias;
  d.robot_model = p.robot_model;
  d.box_model = p.box_model;
  d.quirks = p.quirks;
  d.failures = failures;
  return d;
}

// the block's copy of the parameters in shared memory (every thread reads the same fields)
__device__ const DeviceTaskParams& stage_params(const DeviceTaskParams* global, unsigned char* smem) {
  static_assert(sizeof(DeviceTaskParams) % sizeof(int) == 0, "DeviceTaskParams is copied as ints");
  const int* src = reinterpret_cast<const int*>(global);
  int* dst = reinterpret_cast<int*>(smem);
  for (int i = static_cast<int>(threadIdx.x); i < static_cast<int>(sizeof(DeviceTaskParams) / sizeof(int));
       i += static_cast<int>(blockDim.x))
    dst[i] = src[i];
  __syncthreads();
  return *reinterpret_cast<const DeviceTaskParams*>(smem);
}

__device__ void write_obs(const float* o, float* obs, size_t stride, size_t i) {
  for (int f = 0; f < kObsDim; ++f) obs[static_cast<size_t>(f) * stride + i] = o[f];
}

__global__ void __launch_bounds__(kThreads)
    reset_kernel(const DeviceTaskParams* params, DeviceWorldState s, uint64_t seed) {
  __shared__ alignas(alignof(DeviceTaskParams)) unsigned char smem[sizeof(DeviceTaskParams)];
  const DeviceTaskParams& p = stage_params(params, smem);
  const int w = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
  if (w >= s.num_worlds) return;
  World world;
  hd::reset_world(p, seed, w, 0, world);
  hd::store_world(world, s, w);
}

// padding lanes mirror world 0, as BatchEnv::reset does
__global__ void mirror_padding_kernel(DeviceWorldState s) {
  const int w = s.num_worlds + static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
  if (w >= s.stride) return;
  hd::store_world(hd::load_world(s, 0), s, w);
}

__global__ void __launch_bounds__(kThreads)
    observe_kernel(const DeviceTaskParams* params, DeviceWorldState s, float* obs) {
  __shared__ alignas(alignof(DeviceTaskParams)) unsigned char smem[sizeof(DeviceTaskParams)];
  const DeviceTaskParams& p = stage_params(params, smem);
  const int w = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
  if (w >= s.num_worlds) return;
  float o[kObsDim];
  hd::observe_world(p, hd::load_world(s, w), o);
  write_obs(o, obs, static_cast<size_t>(s.stride), static_cast<size_t>(w));
}

// BatchEnv::step_plain, one thread per world
__global__ void __launch_bounds__(kThreads) step_kernel(const DeviceTaskParams* params, DeviceWorldState s,
                                                        uint64_t seed, const float* actions, StepOutput out) {
  __shared__ alignas(alignof(DeviceTaskParams)) unsigned char smem[sizeof(DeviceTaskParams)];
  const DeviceTaskParams& p = stage_params(params, smem);
  const int w = static_cast<int>(blockIdx.x * blockDim.x + threadIdx.x);
  if (w >= s.num_worlds) return;
  const auto i = static_cast<size_t>(w);
  const auto stride = static_cast<size_t>(s.stride);
  World world = hd::load_world(s, w);
  const StepResult r = hd::step_world(p, seed, w, world, actions[i], actions[stride + i]);
  float o[kObsDim];
  hd::observe_world(p, world, o);
  if (r.done) {
    if (out.terminal_obs) write_obs(o, out.terminal_obs, stride, i);
    hd::reset_world(p, seed, w, world.episode + 1, world);
    hd::observe_world(p, world, o);
  }
  write_obs(o, out.obs, stride, i);
  out.reward[i] = r.reward;
  out.cost[i] = r.cost;
  out.done[i] = r.done ? 1 : 0;
  if (out.goal_met) out.goal_met[i] = r.goal_met ? 1 : 0;
  hd::store_world(world, s, w);
}

int blocks_for(int n) { return (n + kThreads - 1) / kThreads; }

}  // namespace

struct CudaBatchEnv::Impl {
  TaskParams params;
  uint64_t seed = 0;
  DeviceWorldState s;
  DeviceTaskParams* d_params = nullptr;
  int* d_failures = nullptr;
  cudaStream_t stream = nullptr;
  std::vector<void*> allocations;

  template <class T>
  T* alloc(size_t count) {
    void* p = nullptr;
    check(cudaMalloc(&p, count * sizeof(T)), "cudaMalloc");
    allocations.push_back(p);
    check(cudaMemsetAsync(p, 0, count * sizeof(T), stream), "cudaMemset");
    return static_cast<T*>(p);
  }
  ~Impl() {
    for (void* p : allocations) cudaFree(p);
    if (stream) cudaStreamDestroy(stream);
  }

  // calls f(device pointer, host vector) for every field, in WorldState's order
  template <class State, class F>
  static void for_each_field(const DeviceWorldState& d, State& h, F f) {
#define IR2L_FIELD_PAIR(T, name, kind, member) f(d.name, h.name);
    IR2L_WORLD_FIELDS(IR2L_FIELD_PAIR)
#undef IR2L_FIELD_PAIR
  }
};

CudaBatchEnv::CudaBatchEnv(const TaskParams& params, int num_worlds, uint64_t seed) : impl_(new Impl) {
  if (num_worlds <= 0)
    throw std::invalid_argument("CudaBatchEnv: number of worlds must be > 0 (got " + std::to_string(num_worlds) + ")");
  if (std::string err = validate(params); !err.empty())
    throw std::invalid_argument("CudaBatchEnv: task parameters: " + err);
  Impl& m = *impl_;
  m.params = params;
  m.seed = seed;
  check(cudaStreamCreateWithFlags(&m.stream, cudaStreamNonBlocking), "cudaStreamCreate");
  // the sizes WorldState::resize gives
  WorldState shape;
  shape.num_worlds = num_worlds;
  shape.stride = round_up(num_worlds, kBlock);
  shape.num_buttons = params.buttons_num;
  shape.num_hazards = params.hazards_num;
  DeviceWorldState& s = m.s;
  s.num_worlds = shape.num_worlds;
  s.stride = shape.stride;
  s.num_buttons = shape.num_buttons;
  s.num_hazards = shape.num_hazards;
#define IR2L_ALLOC_FIELD(T, name, kind, member) s.name = m.alloc<T>(shape.array_length(FieldKind::kind));
  IR2L_WORLD_FIELDS(IR2L_ALLOC_FIELD)
#undef IR2L_ALLOC_FIELD
  m.d_failures = m.alloc<int>(1);
  m.d_params = m.alloc<DeviceTaskParams>(1);
  const DeviceTaskParams host = device_params(params, m.d_failures);
  check(cudaMemcpyAsync(m.d_params, &host, sizeof host, cudaMemcpyHostToDevice, m.stream), "copy parameters");
  check(cudaStreamSynchronize(m.stream), "cudaStreamSynchronize");
}

CudaBatchEnv::~CudaBatchEnv() = default;

int CudaBatchEnv::num_worlds() const { return impl_->s.num_worlds; }
int CudaBatchEnv::stride() const { return impl_->s.stride; }
const TaskParams& CudaBatchEnv::params() const { return impl_->params; }
uint64_t CudaBatchEnv::seed() const { return impl_->seed; }
void* CudaBatchEnv::stream() const { return impl_->stream; }

void CudaBatchEnv::reset(float* obs) {
  Impl& m = *impl_;
  reset_kernel<<<blocks_for(m.s.num_worlds), kThreads, 0, m.stream>>>(m.d_params, m.s, m.seed);
  check(cudaGetLastError(), "reset kernel launch");
  const int pad = m.s.stride - m.s.num_worlds;
  if (pad > 0) mirror_padding_kernel<<<1, kBlock, 0, m.stream>>>(m.s);
  check(cudaGetLastError(), "padding kernel launch");
  if (obs) observe(obs);
  synchronize();
}

void CudaBatchEnv::observe(float* obs) const {
  if (!obs) throw std::invalid_argument("CudaBatchEnv::observe: obs is required");
  const Impl& m = *impl_;
  observe_kernel<<<blocks_for(m.s.num_worlds), kThreads, 0, m.stream>>>(m.d_params, m.s, obs);
  check(cudaGetLastError(), "observe kernel launch");
}

void CudaBatchEnv::step(const float* actions, const StepOutput& out) {
  if (!actions || !out.obs || !out.reward || !out.cost || !out.done)
    throw std::invalid_argument("CudaBatchEnv::step: actions, obs, reward, cost and done are required");
  Impl& m = *impl_;
  step_kernel<<<blocks_for(m.s.num_worlds), kThreads, 0, m.stream>>>(m.d_params, m.s, m.seed, actions, out);
  check(cudaGetLastError(), "step kernel launch");
}

void CudaBatchEnv::synchronize() const {
  const Impl& m = *impl_;
  check(cudaStreamSynchronize(m.stream), "cudaStreamSynchronize");
  int failures = 0;
  check(cudaMemcpy(&failures, m.d_failures, sizeof failures, cudaMemcpyDeviceToHost), "read failure flags");
  if (failures & (1 << static_cast<int>(LayoutFailure::empty_placement)))
    throw std::runtime_error("CudaBatchEnv: every placement rectangle is empty after shrinking by the keepout");
  if (failures & (1 << static_cast<int>(LayoutFailure::no_layout)))
    throw std::runtime_error("CudaBatchEnv: no valid layout after " + std::to_string(m.params.layout_tries) +
                             " tries: the keepouts do not fit the placement areas");
}

void CudaBatchEnv::download(WorldState& state) const {
  synchronize();
  const Impl& m = *impl_;
  state.resize(m.s.num_worlds, m.s.stride, m.s.num_buttons, m.s.num_hazards);
  Impl::for_each_field(m.s, state, [](const auto* d, auto& h) {
    check(cudaMemcpy(h.data(), d, h.size() * sizeof(h[0]), cudaMemcpyDeviceToHost), "download");
  });
}

void CudaBatchEnv::upload(const WorldState& state) {
  Impl& m = *impl_;
  if (state.num_worlds != m.s.num_worlds || state.stride != m.s.stride || state.num_buttons != m.s.num_buttons ||
      state.num_hazards != m.s.num_hazards)
    throw std::invalid_argument("CudaBatchEnv::upload: the state's shape does not match this batch");
  check(cudaStreamSynchronize(m.stream), "cudaStreamSynchronize");
  Impl::for_each_field(m.s, state, [](auto* d, const auto& h) {
    check(cudaMemcpy(d, h.data(), h.size() * sizeof(h[0]), cudaMemcpyHostToDevice), "upload");
  });
}

}  // namespace ir2l::sim::cuda
