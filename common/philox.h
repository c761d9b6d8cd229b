// Counter-based random numbers: Philox4x32-10 (Salmon et al., "Parallel random numbers: as easy as
// 1, 2, 3", SC'11). A draw is a pure function of (key, counter), so every world, episode and draw
// has its own stream and results never depend on thread count, batch split or call order.
#pragma once

#include <cstdint>

#include "common/hd.h"

namespace ir2l {

struct Philox4x32 {
  static constexpr uint32_t kMul0 = 0xD2511F53u;
  static constexpr uint32_t kMul1 = 0xCD9E8D57u;
  static constexpr uint32_t kWeyl0 = 0x9E3779B9u;
  static constexpr uint32_t kWeyl1 = 0xBB67AE85u;

  struct Block {
    uint32_t v[4];
  };

  // ten rounds of the Philox bijection on counter c under key k
  IR2L_HD static constexpr Block generate(uint32_t c0, uint32_t c1, uint32_t c2, uint32_t c3, uint32_t k0,
                                          uint32_t k1) {
    for (int round = 0; round < 10; ++round) {
      const uint64_t p0 = uint64_t{kMul0} * c0;
      const uint64_t p1 = uint64_t{kMul1} * c2;
      const uint32_t hi0 = static_cast<uint32_t>(p0 >> 32), lo0 = static_cast<uint32_t>(p0);
      const uint32_t hi1 = static_cast<uint32_t>(p1 >> 32), lo1 = static_cast<uint32_t>(p1);
      c0 = hi1 ^ c1 ^ k0;
      c1 = lo1;
      c2 = hi0 ^ c3 ^ k1;
      c3 = lo0;
      k0 += kWeyl0;
      k1 += kWeyl1;
    }
    return Block{{c0, c1, c2, c3}};
  }
};

// Uniform float in [0, 1) from the top 24 bits of a 32-bit word (exactly representable).
IR2L_HD constexpr float uniform01(uint32_t bits) { return static_cast<float>(bits >> 8) * (1.0f / 16777216.0f); }

// A stream of draws keyed by (seed, a, b, stream): typically a = world index, b = episode index,
// stream = which consumer (layout sampling, policy noise, ...). `draw` counts 4-word blocks.
class CounterRng {
 public:
  IR2L_HD constexpr CounterRng(uint64_t seed, uint32_t a, uint32_t b, uint32_t stream)
      : k0_(static_cast<uint32_t>(seed)), k1_(static_cast<uint32_t>(seed >> 32)), a_(a), b_(b), stream_(stream) {}

  // the four words of block `index` of this stream
  IR2L_HD constexpr Philox4x32::Block block(uint32_t index) const {
    return Philox4x32::generate(a_, b_, stream_, index, k0_, k1_);
  }

  // next uniform in [0, 1); consumes one word, refills every four
  IR2L_HD float uniform() {
    if (used_ == 4) {
      cache_ = block(next_block_++);
      used_ = 0;
    }
    return uniform01(cache_.v[used_++]);
  }
  IR2L_HD float uniform(float lo, float hi) { return lo + (hi - lo) * uniform(); }
  IR2L_HD uint32_t bits() {
    if (used_ == 4) {
      cache_ = block(next_block_++);
      used_ = 0;
    }
    return cache_.v[used_++];
  }
  // uniform integer in [0, n) (n small; bias below 2^-24 is irrelevant here)
  IR2L_HD int index(int n) {
    int i = static_cast<int>(uniform() * static_cast<float>(n));
    return i < n ? i : n - 1;
  }
  IR2L_HD uint32_t blocks_used() const { return next_block_; }
  // continues the stream at block `index` (e.g. after a reset consumed some blocks)
  IR2L_HD void seek(uint32_t index) {
    next_block_ = index;
    used_ = 4;
  }

 private:
  uint32_t k0_, k1_, a_, b_, stream_;
  uint32_t next_block_ = 0;
  uint32_t used_ = 4;
  Philox4x32::Block cache_{};
};

// Stream identifiers: one per consumer, so adding draws to one never shifts another.
enum RngStream : uint32_t {
  kStreamLayout = 1,    // world layout at reset and goal / button re-draws in the episode
  kStreamActions = 2,   // random-policy actions (rollout, benchmarks)
  kStreamPolicy = 3,    // Gaussian policy noise
  kStreamInstinct = 4,  // Gaussian instinct noise
  kStreamInit = 5,      // network initialisation
};

}  // namespace ir2l
