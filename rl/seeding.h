// Derived seeds: every random stream of a run is keyed by the run seed and what it is for
// (which update, which purpose), so a run can restart at any update with the same draws.
#pragma once

#include <cstdint>

namespace ir2l::rl {

// purposes (mixed into the seed; distinct from the RngStream ids of common/philox.h)
enum class SeedPurpose : std::uint64_t { env = 1, noise = 2, minibatch = 3, eval = 4, final_eval = 5, init = 6 };

inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

inline std::uint64_t derive_seed(std::uint64_t seed, SeedPurpose purpose, std::uint64_t index) {
  return splitmix64(splitmix64(splitmix64(seed) ^ static_cast<std::uint64_t>(purpose)) ^ index);
}

inline constexpr std::uint32_t kStreamMinibatch = 16;  // minibatch permutations

}  // namespace ir2l::rl
