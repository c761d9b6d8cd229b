// Philox4x32-10 (common/philox.h) against the known-answer vectors of the Random123 distribution
// (D. E. Shaw Research, file `kat_vectors`, the three "philox4x32 10" lines; the same lines are
// quoted in DEShawResearch/Random123-Boost, libs/random/test/test_philox.cpp). Columns there:
// counter (4 words), key (2 words), expected output (4 words). Matching all three pins down the
// multipliers, which word each one multiplies, the Weyl constants, the order of rounds and key
// bumps, the word permutation and the round count: a mistake in any of them changes every word.
#include "common/philox.h"

#include <gtest/gtest.h>

#include <cstdint>

namespace ir2l {
namespace {

struct KnownAnswer {
  const char* name;
  uint32_t ctr[4];
  uint32_t key[2];
  uint32_t expected[4];
};

constexpr KnownAnswer kKat[] = {
    {"zeros", {0, 0, 0, 0}, {0, 0}, {0x6627e8d5u, 0xe169c58du, 0xbc57ac4cu, 0x9b00dbd8u}},
    {"ones",
     {0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu},
     {0xffffffffu, 0xffffffffu},
     {0x408f276du, 0x41c83b0eu, 0xa20bc7c6u, 0x6d5451fdu}},
    {"pi digits",
     {0x243f6a88u, 0x85a308d3u, 0x13198a2eu, 0x03707344u},
     {0xa4093822u, 0x299f31d0u},
     {0xd16cfe09u, 0x94fdccebu, 0x5001e420u, 0x24126ea1u}},
};

TEST(Philox4x32, Random123KnownAnswers) {
  for (const KnownAnswer& k : kKat) {
    const Philox4x32::Block b = Philox4x32::generate(k.ctr[0], k.ctr[1], k.ctr[2], k.ctr[3], k.key[0], k.key[1]);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(b.v[i], k.expected[i]) << k.name << ", word " << i;
  }
}

// generate is constexpr: the zeros vector holds at compile time too
static_assert(Philox4x32::generate(0, 0, 0, 0, 0, 0).v[0] == 0x6627e8d5u);
static_assert(Philox4x32::generate(0, 0, 0, 0, 0, 0).v[3] == 0x9b00dbd8u);

// CounterRng(seed, a, b, stream).block(i) is Philox on counter (a, b, stream, i) under key
// (low, high word of seed): the same vectors through the stream interface, and its word order
TEST(Philox4x32, CounterRngMapsSeedAndCounterOntoTheKnownAnswers) {
  for (const KnownAnswer& k : kKat) {
    const uint64_t seed = (uint64_t{k.key[1]} << 32) | k.key[0];
    CounterRng rng(seed, k.ctr[0], k.ctr[1], k.ctr[2]);
    const Philox4x32::Block b = rng.block(k.ctr[3]);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(b.v[i], k.expected[i]) << k.name << ", word " << i;
    rng.seek(k.ctr[3]);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(rng.bits(), k.expected[i]) << k.name << ", bits() " << i;
  }
}

}  // namespace
}  // namespace ir2l
