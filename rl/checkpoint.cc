#include "rl/checkpoint.h"

#include <cstring>
#include <fstream>
#include <iterator>

#include "common/atomic_file.h"
#include "rl/train_config.h"

namespace ir2l::rl {
namespace {

constexpr char kMagic[8] = {'I', 'R', '2', 'L', 'C', 'K', 'P', 'T'};
constexpr std::uint32_t kLagrangianTag = 0x5247414c;  // "LAGR": the optional PPO-Lagrangian section

std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

class Writer {
 public:
  template <class T>
  void pod(const T& v) {
    out.append(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  void str(const std::string& s) {
    pod<std::uint64_t>(s.size());
    out += s;
  }
  template <class V>
  void vec(const V& v) {
    pod<std::uint64_t>(v.size());
    out.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(typename V::value_type));
  }
  std::string out;
};

class Reader {
 public:
  Reader(const std::string& data, const std::string& file) : d_(data), file_(file) {}
  template <class T>
  T pod() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, d_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string str() {
    const auto n = pod<std::uint64_t>();
    need(n);
    std::string s = d_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  template <class V>
  void vec(V& v, std::size_t expected, const char* what) {
    const auto n = pod<std::uint64_t>();
    if (n != expected)
      throw CheckpointError(file_ + ": " + what + " has " + std::to_string(n) + " values, expected " +
                            std::to_string(expected) + " (mismatched network)");
    need(n * sizeof(typename V::value_type));
    v.resize(n);
    std::memcpy(v.data(), d_.data() + pos_, n * sizeof(typename V::value_type));
    pos_ += n * sizeof(typename V::value_type);
  }
  bool at_end() const { return pos_ == d_.size(); }

 private:
  void need(std::size_t n) const {
    if (pos_ + n > d_.size()) throw CheckpointError(file_ + ": payload truncated");
  }
  const std::string& d_;
  std::string file_;
  std::size_t pos_ = 0;
};

void write_net(Writer& w, const std::optional<ActorCritic>& net) {
  w.pod<std::uint8_t>(net ? 1 : 0);
  if (!net) return;
  const TowerShape& s = net->shape();
  w.pod<std::int32_t>(s.input);
  w.pod<std::int32_t>(s.output);
  w.pod<std::int32_t>(s.hidden_layers);
  w.pod<std::int32_t>(s.hidden_width);
  w.vec(net->actor.params);
  w.vec(net->critic.params);
}

void read_net(Reader& r, std::optional<ActorCritic>& net, const std::string& file) {
  net.reset();
  if (!r.pod<std::uint8_t>()) return;
  TowerShape s;
  s.input = r.pod<std::int32_t>();
  s.output = r.pod<std::int32_t>();
  s.hidden_layers = r.pod<std::int32_t>();
  s.hidden_width = r.pod<std::int32_t>();
  if (s.input <= 0 || s.input > 4096 || s.output <= 0 || s.output > 64 || s.hidden_layers <= 0 ||
      s.hidden_layers > 64 || s.hidden_width <= 0 || s.hidden_width > 65536)
    throw CheckpointError(file + ": implausible network shape");
  net.emplace(s, 1.0f);
  r.vec(net->actor.params, net->actor.params.size(), "actor");
  r.vec(net->critic.params, net->critic.params.size(), "critic");
}

void write_rms(Writer& w, const RunningMeanStd& s) {
  w.pod<std::int32_t>(s.dim());
  w.vec(s.mean());
  w.vec(s.var());
  w.pod<double>(s.count());
}

void read_rms(Reader& r, RunningMeanStd& s, int dim, const std::string& file) {
  const int d = r.pod<std::int32_t>();
  if (d != dim)
    throw CheckpointError(file + ": normalizer of dimension " + std::to_string(d) + ", expected " +
                          std::to_string(dim));
  s = RunningMeanStd(dim);
  r.vec(s.mean(), static_cast<std::size_t>(dim), "normalizer mean");
  r.vec(s.var(), static_cast<std::size_t>(dim), "normalizer var");
  s.set_count(r.pod<double>());
}

}  // namespace

void AdamState::reset(const ActorCritic& net) {
  step = 0;
  m_actor.assign(net.actor.params.size(), 0.0f);
  v_actor.assign(net.actor.params.size(), 0.0f);
  m_critic.assign(net.critic.params.size(), 0.0f);
  v_critic.assign(net.critic.params.size(), 0.0f);
  m_cost.clear();
  v_cost.clear();
}

void AdamState::reset_cost(const kernels::Mlp& cost_critic) {
  m_cost.assign(cost_critic.params.size(), 0.0f);
  v_cost.assign(cost_critic.params.size(), 0.0f);
}

void save_checkpoint(const std::string& path, const Agent& agent, const RunState& state) {
  Writer w;
  w.str(state.config_text);
  const RunCounters& c = state.counters;
  w.pod<std::int32_t>(c.update);
  w.pod<double>(c.samples);
  w.pod<double>(c.collisions);
  w.pod<double>(c.best_eval);
  w.pod<double>(c.wall_s);
  write_net(w, agent.policy);
  write_net(w, agent.instinct);
  w.pod<std::int64_t>(state.adam.step);
  w.vec(state.adam.m_actor);
  w.vec(state.adam.v_actor);
  w.vec(state.adam.m_critic);
  w.vec(state.adam.v_critic);
  write_rms(w, agent.obs_rms);
  write_rms(w, agent.ret_rms);
  if (agent.cost_critic) {
    w.pod<std::uint32_t>(kLagrangianTag);
    w.vec(agent.cost_critic->params);
    w.vec(state.adam.m_cost);
    w.vec(state.adam.v_cost);
    w.pod<double>(state.lagrange.lambda);
    w.pod<double>(state.lagrange.m);
    w.pod<double>(state.lagrange.v);
    w.pod<std::int64_t>(state.lagrange.step);
  }

  AtomicFile f(path, /*overwrite=*/true);
  std::ostream& o = f.stream();
  o.write(kMagic, sizeof kMagic);
  const std::uint32_t version = kCheckpointVersion;
  const std::uint64_t size = w.out.size(), sum = fnv1a(w.out);
  o.write(reinterpret_cast<const char*>(&version), sizeof version);
  o.write(reinterpret_cast<const char*>(&size), sizeof size);
  o.write(reinterpret_cast<const char*>(&sum), sizeof sum);
  o.write(w.out.data(), static_cast<std::streamsize>(w.out.size()));
  f.commit();
}

void load_checkpoint(const std::string& path, Agent& agent, RunState& state) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CheckpointError(path + ": cannot open checkpoint");
  const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  constexpr std::size_t header = sizeof kMagic + 4 + 8 + 8;
  if (data.size() < header || std::memcmp(data.data(), kMagic, sizeof kMagic) != 0)
    throw CheckpointError(path + ": not an ir2l checkpoint (bad magic)");
  std::uint32_t version;
  std::uint64_t size, sum;
  std::memcpy(&version, data.data() + 8, 4);
  std::memcpy(&size, data.data() + 12, 8);
  std::memcpy(&sum, data.data() + 20, 8);
  if (version != kCheckpointVersion)
    throw CheckpointError(path + ": checkpoint format version " + std::to_string(version) + ", this build reads " +
                          std::to_string(kCheckpointVersion));
  if (data.size() - header != size)
    throw CheckpointError(path + ": truncated or padded (payload " + std::to_string(data.size() - header) +
                          " bytes, header says " + std::to_string(size) + ")");
  const std::string payload = data.substr(header);
  if (fnv1a(payload) != sum) throw CheckpointError(path + ": checksum mismatch (corrupt file)");

  Reader r(payload, path);
  Agent a;
  RunState s;
  s.config_text = r.str();
  s.counters.update = r.pod<std::int32_t>();
  s.counters.samples = r.pod<double>();
  s.counters.collisions = r.pod<double>();
  s.counters.best_eval = r.pod<double>();
  s.counters.wall_s = r.pod<double>();
  read_net(r, a.policy, path);
  read_net(r, a.instinct, path);
  s.adam.step = r.pod<std::int64_t>();
  // moments: sizes are those of the trained network, checked by the trainer
  for (AlignedVector<float>* v : {&s.adam.m_actor, &s.adam.v_actor, &s.adam.m_critic, &s.adam.v_critic}) {
    const auto n = r.pod<std::uint64_t>();
    if (n > (1ull << 34)) throw CheckpointError(path + ": implausible optimizer size");
    v->resize(n);
    for (std::uint64_t k = 0; k < n; ++k) (*v)[k] = r.pod<float>();
  }
  if (!a.policy) throw CheckpointError(path + ": holds no policy network");
  read_rms(r, a.obs_rms, sim::kObsDim, path);
  read_rms(r, a.ret_rms, 1, path);
  if (!r.at_end()) {
    if (r.pod<std::uint32_t>() != kLagrangianTag) throw CheckpointError(path + ": trailing data after the payload");
    const ActorCritic& p = *a.policy;
    a.cost_critic.emplace(value_tower(p.shape()));
    r.vec(a.cost_critic->params, a.cost_critic->params.size(), "cost critic");
    // the moments are empty in a weights-only checkpoint
    const std::size_t moments = s.adam.m_actor.empty() ? 0 : a.cost_critic->params.size();
    r.vec(s.adam.m_cost, moments, "cost critic's Adam m");
    r.vec(s.adam.v_cost, moments, "cost critic's Adam v");
    s.lagrange.lambda = r.pod<double>();
    s.lagrange.m = r.pod<double>();
    s.lagrange.v = r.pod<double>();
    s.lagrange.step = r.pod<std::int64_t>();
  }
  if (!r.at_end()) throw CheckpointError(path + ": trailing data after the payload");
  // the towers compute in the precision they were trained in (the stored config's `precision`)
  kernels::Precision p = kernels::Precision::kFp32;
  try {
    p = stored_precision(s.config_text, path + " (stored config)");
  } catch (const ConfigError& e) {
    throw CheckpointError(e.what());
  }
  for (auto* net : {&a.policy, &a.instinct})
    if (*net) (*net)->set_precision(p);
  if (a.cost_critic) a.cost_critic->precision = p;
  agent = std::move(a);
  state = std::move(s);
}

bool has_optimizer_state(const RunState& state) { return !state.adam.m_actor.empty(); }

void strip_optimizer(RunState& state) {
  state.adam = AdamState{};
  const double lambda = state.lagrange.lambda;
  state.lagrange = LagrangeState{};
  state.lagrange.lambda = lambda;
}

}  // namespace ir2l::rl
