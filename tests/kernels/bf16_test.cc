// BF16 GEMMs: rounding, every available path against the plain twin (the defined order of
// kernels/bf16.h, bit for bit), towers, thread counts, edges, and the backward against finite
// differences of the exact function.
#include "kernels/bf16.h"

#include <gtest/gtest.h>

#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "kernels/dense.h"
#include "kernels/gemm.h"
#include "kernels/mlp.h"
#include "kernels/packed_tower.h"
#include "kernels/simd_tanh.h"
#include "kernels/tower.h"
#include "tests/kernels/test_util.h"

namespace ir2l::kernels {
namespace {

using test::bit_equal;
using test::random_vec;
using test::with_threads;

std::uint32_t bits(float x) { return std::bit_cast<std::uint32_t>(x); }
float from_bits(std::uint32_t u) { return std::bit_cast<float>(u); }

// every path this CPU has, the emulation first
std::vector<Bf16Path> available_paths() {
  std::vector<Bf16Path> v;
  for (Bf16Path p : {Bf16Path::kEmulated, Bf16Path::kAvx512Bf16, Bf16Path::kAmx})
    if (bf16_path_available(p)) v.push_back(p);
  return v;
}

struct PathScope {
  explicit PathScope(Bf16Path p) { set_bf16_path(p); }
  ~PathScope() { reset_bf16_path(); }
};

TEST(Bf16Round, NearestEvenAndSpecialValues) {
  EXPECT_EQ(bf16_round(1.0f), 1.0f);
  EXPECT_EQ(bf16_round(1.0f + 0x1p-8f), 1.0f);                       // halfway, to even (down)
  EXPECT_EQ(bf16_round(1.0f + 3 * 0x1p-8f), 1.0f + 0x1p-6f);         // halfway, to even (up)
  EXPECT_EQ(bf16_round(1.0f + 0x1p-8f + 0x1p-20f), 1.0f + 0x1p-7f);  // above halfway
  EXPECT_EQ(bf16_round(-1.0f - 0x1p-8f - 0x1p-20f), -1.0f - 0x1p-7f);
  EXPECT_EQ(bits(bf16_round(-0.0f)), bits(-0.0f));
  EXPECT_EQ(bf16_round(std::numeric_limits<float>::infinity()), std::numeric_limits<float>::infinity());
  EXPECT_EQ(bf16_round(FLT_MAX), std::numeric_limits<float>::infinity());  // rounds past the largest BF16
  EXPECT_TRUE(std::isnan(bf16_round(std::numeric_limits<float>::quiet_NaN())));
  EXPECT_TRUE(std::isnan(bf16_round(from_bits(0x7F800001u))));  // a signalling NaN whose payload is low bits
  EXPECT_EQ(bf16_bits(3.14159265f), 0x4049u);
  EXPECT_EQ(bf16_bits(from_bits(0x00000001u)), 0x0000u);  // the smallest denormal rounds to +0
}

TEST(Bf16Round, VectorisedEqualsScalarOnEveryKindOfBitPattern) {
  CounterRng rng(7, 1, 2, kStreamActions);
  std::vector<float> v(4099);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = from_bits(rng.bits());
  const std::uint32_t special[] = {0x7F800000u, 0xFF800000u, 0x7FC00000u, 0x7F800001u, 0xFFFFFFFFu, 0x00000001u,
                                   0x807FFFFFu, 0x3F808000u, 0x3F818000u, 0x7F7FFFFFu, 0x00000000u, 0x80000000u};
  for (std::size_t i = 0; i < std::size(special); ++i) v[i * 37] = from_bits(special[i]);
  std::vector<float> w = v;
  bf16_round_inplace(w.data(), w.size());
  for (std::size_t i = 0; i < v.size(); ++i) ASSERT_EQ(bits(w[i]), bits(bf16_round(v[i]))) << "element " << i;
}

TEST(Bf16Path, NamesParsingAndSelection) {
  Precision p = Precision::kFp32;
  EXPECT_TRUE(parse_precision("bf16", &p));
  EXPECT_EQ(p, Precision::kBf16);
  EXPECT_TRUE(parse_precision("fp32", &p));
  EXPECT_EQ(p, Precision::kFp32);
  EXPECT_FALSE(parse_precision("fp16", &p));
  EXPECT_STREQ(precision_name(Precision::kBf16), "bf16");
  EXPECT_TRUE(bf16_path_available(Bf16Path::kEmulated));
  EXPECT_TRUE(bf16_path_available(bf16_best_path()));
  std::printf("[ bf16 ] paths on this CPU:");
  for (Bf16Path q : available_paths()) std::printf(" %s", bf16_path_name(q));
  std::printf("; best %s\n", bf16_path_name(bf16_best_path()));
  for (Bf16Path q : {Bf16Path::kAvx512Bf16, Bf16Path::kAmx})
    if (!bf16_path_available(q)) {
      EXPECT_THROW(set_bf16_path(q), std::invalid_argument);
    }
  EXPECT_EQ(bf16_active_path(), bf16_best_path());
}

// one GEMM case: op(A) M x K, op(B) K x N
struct GemmCase {
  int M, N, K;
  bool ta, tb;
  int mode;  // 0 bias, 1 no bias, 2 accumulate, 3 bias_cols
  Activation act;
};

struct GemmData {
  AlignedVector<float> A, B, bias, C0;
  int lda = 0, ldb = 0, ldc = 0;
};

GemmData make_data(const GemmCase& c, std::uint32_t seed) {
  GemmData d;
  d.lda = (c.ta ? c.M : c.K) + 3;
  d.ldb = (c.tb ? c.K : c.N) + 5;
  d.ldc = c.N + 2;
  d.A = random_vec(static_cast<std::size_t>(c.ta ? c.K : c.M) * d.lda, seed, -1.0f, 1.0f);
  d.B = random_vec(static_cast<std::size_t>(c.tb ? c.N : c.K) * d.ldb, seed + 1, -1.0f, 1.0f);
  d.bias = random_vec(static_cast<std::size_t>(std::max(c.M, c.N)), seed + 2, -0.5f, 0.5f);
  d.C0 = random_vec(static_cast<std::size_t>(c.M) * d.ldc, seed + 3, -2.0f, 2.0f);
  return d;
}

GemmArgs args(const GemmCase& c, const GemmData& d, float* C) {
  GemmArgs g;
  g.trans_a = c.ta;
  g.trans_b = c.tb;
  g.M = c.M;
  g.N = c.N;
  g.K = c.K;
  g.A = d.A.data();
  g.lda = d.lda;
  g.B = d.B.data();
  g.ldb = d.ldb;
  g.C = C;
  g.ldc = d.ldc;
  g.bias = c.mode == 0 ? d.bias.data() : nullptr;
  g.bias_cols = c.mode == 3 ? d.bias.data() : nullptr;
  g.accumulate = c.mode == 2;
  g.act = c.act;
  g.precision = Precision::kBf16;
  return g;
}

// the plain twin before the activation, then the fast path's own tanh (so the comparison is exact)
AlignedVector<float> plain_result(const GemmCase& c, const GemmData& d) {
  AlignedVector<float> C = d.C0;
  GemmArgs g = args(c, d, C.data());
  g.act = Activation::kIdentity;
  gemm_plain(g);
  if (c.act == Activation::kTanh)
    for (int i = 0; i < c.M; ++i) simd::tanh_inplace(C.data() + static_cast<long>(i) * d.ldc, c.N);
  return C;
}

std::vector<GemmCase> gemm_cases() {
  std::vector<GemmCase> v;
  const int shapes[][3] = {{1, 1, 1},    {3, 5, 7},    {13, 17, 33},   {12, 32, 64}, {37, 70, 95},
                           {64, 24, 94}, {24, 64, 92}, {50, 33, 1030}, {16, 129, 2}, {33, 31, 31}};
  int i = 0;
  for (const auto& s : shapes)
    for (int t = 0; t < 4; ++t, ++i)
      v.push_back(
          {s[0], s[1], s[2], (t & 1) != 0, (t & 2) != 0, i % 4, i % 3 ? Activation::kTanh : Activation::kIdentity});
  return v;
}

TEST(Bf16Gemm, EveryPathBitIdenticalToThePlainTwin) {
  for (Bf16Path p : available_paths()) {
    PathScope scope(p);
    int n = 0;
    for (const GemmCase& c : gemm_cases()) {
      const GemmData d = make_data(c, 100 + static_cast<std::uint32_t>(n++));
      const AlignedVector<float> want = plain_result(c, d);
      AlignedVector<float> got = d.C0;
      gemm(args(c, d, got.data()), true);
      ASSERT_TRUE(bit_equal(got.data(), want.data(), got.size()))
          << bf16_path_name(p) << " M=" << c.M << " N=" << c.N << " K=" << c.K << " ta=" << c.ta << " tb=" << c.tb
          << " mode=" << c.mode;
    }
    std::printf("[ bf16 ] %s: %d GEMM shapes bit-identical to the plain twin\n", bf16_path_name(p), n);
  }
}

TEST(Bf16Gemm, HardwarePathsRunWhereTheCpuHasThem) {
  const auto paths = available_paths();
  if (paths.size() == 1) GTEST_SKIP() << "this CPU has neither AVX512-BF16 nor AMX: only the emulation runs here";
  EXPECT_NE(bf16_best_path(), Bf16Path::kEmulated);
}

TEST(Bf16Gemm, PackedOperandsAndRowRangesGiveTheSameBits) {
  // the packed towers' entry points: pre-packed A (W), pre-packed B (Wᵀ, sample-major), gemm_rows
  const GemmCase c{40, 50, 94, false, false, 0, Activation::kTanh};
  const GemmData d = make_data(c, 7);
  const AlignedVector<float> want = plain_result(c, d);
  AlignedVector<float> pa(packed_a_size(c.M, c.K));
  AlignedVector<float> got = d.C0;
  GemmArgs g = args(c, d, got.data());
  pack_a_matrix(g, pa.data(), true);
  g.packed_a = pa.data();
  gemm(g, true);
  EXPECT_TRUE(bit_equal(got.data(), want.data(), got.size()));
  got = d.C0;
  const int mr = gemm_row_block();
  for (int m0 = 0; m0 < c.M; m0 += 2 * mr) gemm_rows(g, m0, std::min(c.M, m0 + 2 * mr));
  EXPECT_TRUE(bit_equal(got.data(), want.data(), got.size()));
  // packed B with a per-column bias
  const GemmCase cb{30, 40, 64, false, true, 3, Activation::kTanh};
  const GemmData db = make_data(cb, 9);
  const AlignedVector<float> want_b = plain_result(cb, db);
  AlignedVector<float> pb(packed_b_size(cb.N, cb.K));
  AlignedVector<float> got_b = db.C0;
  GemmArgs gb = args(cb, db, got_b.data());
  pack_b_matrix(gb, pb.data());
  gb.packed_b = pb.data();
  gemm(gb, false);
  EXPECT_TRUE(bit_equal(got_b.data(), want_b.data(), got_b.size()));
}

TEST(Bf16Gemm, DenormalsAndSignedZerosFollowTheDefinedRules) {
  // products below FLT_MIN flush to zero, denormal inputs read as zero, an exact -0 sum becomes +0
  const int M = 5, N = 19, K = 9;
  AlignedVector<float> A(M * K), B(K * N), bias(M), C(M * N, 1.0f), P(M * N, 1.0f);
  for (int i = 0; i < M * K; ++i) A[i] = (i % 3 == 0) ? 1e-20f : (i % 3 == 1 ? -0.0f : 3e-39f);
  for (int i = 0; i < K * N; ++i) B[i] = (i % 2 == 0) ? 2e-20f : -1e-19f;
  for (int i = 0; i < M; ++i) bias[i] = i == 0 ? -0.0f : (i == 1 ? 1e-39f : 1e-38f * static_cast<float>(i));
  GemmArgs g;
  g.M = M;
  g.N = N;
  g.K = K;
  g.A = A.data();
  g.lda = K;
  g.B = B.data();
  g.ldb = N;
  g.bias = bias.data();
  g.ldc = N;
  g.precision = Precision::kBf16;
  g.C = P.data();
  gemm_plain(g);
  for (int j = 0; j < N; ++j) EXPECT_EQ(bits(P[j]), 0u) << "row 0 (bias -0, products flushed) gives +0";
  for (Bf16Path p : available_paths()) {
    PathScope scope(p);
    std::fill(C.begin(), C.end(), 1.0f);
    g.C = C.data();
    gemm(g, true);
    EXPECT_TRUE(bit_equal(C.data(), P.data(), C.size())) << bf16_path_name(p);
  }
}

TEST(Bf16Gemm, TiesAndLargeValuesRoundAsTheTwinOnEveryPath) {
  // inputs exactly halfway between two BF16 numbers (to even, up and down), just off halfway, and
  // large magnitudes whose rounding carries into the exponent: the vectorised packs of the hardware
  // paths round as bf16_round, in every transpose and across 16-row groups
  const float ties[] = {1.0f + 0x1p-8f,
                        1.0f + 3 * 0x1p-8f,
                        -(1.0f + 0x1p-8f),
                        1.0f + 0x1p-8f + 0x1p-23f,
                        1.0f + 0x1p-8f - 0x1p-23f,
                        0x1.FFFFFEp+60f,
                        -0x1.FF8p-3f,
                        0.0f,
                        -0.0f};
  for (int t = 0; t < 4; ++t) {
    const GemmCase c{29, 37, 67, (t & 1) != 0, (t & 2) != 0, 0, Activation::kIdentity};
    GemmData d = make_data(c, 300 + static_cast<std::uint32_t>(t));
    for (std::size_t i = 0; i < d.A.size(); i += 2) d.A[i] = ties[i % std::size(ties)] * (i % 5 == 0 ? 0x1p-62f : 1.0f);
    for (std::size_t i = 1; i < d.B.size(); i += 2) d.B[i] = ties[(i / 3) % std::size(ties)] * 0x1p-62f;
    const AlignedVector<float> want = plain_result(c, d);
    for (Bf16Path p : available_paths()) {
      PathScope scope(p);
      AlignedVector<float> got = d.C0;
      gemm(args(c, d, got.data()), true);
      EXPECT_TRUE(bit_equal(got.data(), want.data(), got.size()))
          << bf16_path_name(p) << " ta=" << c.ta << " tb=" << c.tb;
    }
  }
}

TEST(Bf16Gemm, CloseToTheExactProductOfTheRoundedInputs) {
  // FP32 accumulation of exact BF16 products: within K·2⁻²⁴ of Σ|a||b| of the double sum
  const GemmCase c{33, 45, 512, false, false, 1, Activation::kIdentity};
  const GemmData d = make_data(c, 21);
  AlignedVector<float> C = d.C0;
  gemm(args(c, d, C.data()), true);
  double worst = 0;
  for (int i = 0; i < c.M; ++i)
    for (int j = 0; j < c.N; ++j) {
      double s = 0, mag = 0;
      for (int k = 0; k < c.K; ++k) {
        const double a = bf16_round(d.A[static_cast<long>(i) * d.lda + k]);
        const double b = bf16_round(d.B[static_cast<long>(k) * d.ldb + j]);
        s += a * b;
        mag += std::fabs(a * b);
      }
      worst = std::max(worst, std::fabs(C[static_cast<long>(i) * d.ldc + j] - s) / mag);
    }
  std::printf("[ bf16 ] worst |C - exact| / sum|ab| at K=512: %.2e\n", worst);
  EXPECT_LT(worst, c.K * 0x1p-24);
}

TEST(Bf16Gemm, IndependentOfTheThreadCount) {
  const GemmCase c{70, 300, 200, false, true, 0, Activation::kTanh};
  const GemmData d = make_data(c, 31);
  for (Bf16Path p : available_paths()) {
    PathScope scope(p);
    AlignedVector<float> ref = d.C0;
    with_threads(1, [&] { gemm(args(c, d, ref.data()), true); });
    for (int t : {2, 3, 5, 8}) {
      AlignedVector<float> got = d.C0;
      with_threads(t, [&] { gemm(args(c, d, got.data()), true); });
      EXPECT_TRUE(bit_equal(got.data(), ref.data(), got.size())) << bf16_path_name(p) << " threads " << t;
    }
  }
}

TEST(Bf16Gemm, Fp32PathUntouchedByTheSwitch) {
  // precision kFp32 (the default) is the FP32 engine: its result differs from BF16's
  const GemmCase c{20, 30, 64, false, false, 0, Activation::kIdentity};
  const GemmData d = make_data(c, 41);
  AlignedVector<float> f = d.C0, b = d.C0;
  GemmArgs g = args(c, d, f.data());
  g.precision = Precision::kFp32;
  gemm(g, true);
  gemm(args(c, d, b.data()), true);
  EXPECT_FALSE(bit_equal(f.data(), b.data(), f.size()));
  AlignedVector<float> e = d.C0;
  g.C = e.data();
  gemm_plain(g);
  EXPECT_LT(test::max_rel_err(f.data(), e.data(), f.size()), 1e-5);
}

Mlp bf16_net(int in, int hidden, int out, std::uint64_t seed) {
  Mlp net({in, hidden, hidden, out}, Activation::kTanh, Activation::kTanh);
  net.init(seed, 0);
  net.precision = Precision::kBf16;
  return net;
}

TEST(Bf16Tower, InferTrainForwardAndPackedTowerAgreeBitForBit) {
  const Mlp net = bf16_net(94, 64, 3, 5);
  for (int N : {1, 7, 24, 37, 130, 300}) {
    auto X = random_vec(static_cast<std::size_t>(94) * N, 50 + static_cast<std::uint32_t>(N));
    AlignedVector<float> y_inf(3 * static_cast<std::size_t>(N)), y_plain = y_inf, y_packed = y_inf;
    tower_infer(net, X.data(), N, N, y_inf.data(), N);
    TowerActivations acts;
    tower_forward_train(net, X.data(), N, N, acts);
    for (int i = 0; i < 3; ++i)
      ASSERT_EQ(std::memcmp(acts.out(2) + static_cast<long>(i) * acts.ld(), y_inf.data() + i * N, N * sizeof(float)), 0)
          << "N=" << N;
    const PackedTower pt(net);
    for (int threads : {1, 2, 3}) {
      pt.infer(X.data(), N, N, y_packed.data(), N, threads);
      ASSERT_TRUE(bit_equal(y_packed.data(), y_inf.data(), y_inf.size())) << "N=" << N << " threads " << threads;
    }
    // the plain twin uses std::tanh instead of the rational tanh (2.8e-7 apart); a hidden activation
    // that lands on the other side of a BF16 rounding boundary moves that input by one BF16 step
    // (2⁻⁸ relative), so the towers agree to BF16's resolution, not bit for bit
    tower_infer_plain(net, X.data(), N, N, y_plain.data(), N);
    EXPECT_LT(test::max_rel_err(y_inf.data(), y_plain.data(), y_inf.size()), 2e-3) << "N=" << N;
  }
}

TEST(Bf16Tower, PackedTowersOnEveryPathAgreeBitForBit) {
  // a tower packed under each path (AVX512-BF16: W and Wᵀ packed for the unit) and tower_infer on it
  // against tower_infer on the emulation and the training forward (the active path's GEMM): odd widths (K padded to
  // pairs, partial blocks of 12 rows and panels of 32 columns), sample-major and feature-major
  // batches, more than kPackedRowSplitMax samples (tiles), groups, 1-3 threads
  struct Shape {
    int in, hidden, out;
  };
  for (const Shape sh : {Shape{37, 49, 2}, Shape{94, 64, 3}, Shape{93, 130, 5}}) {
    const Mlp net = bf16_net(sh.in, sh.hidden, sh.out, 11 + static_cast<std::uint64_t>(sh.hidden));
    const Mlp other = bf16_net(sh.in, sh.hidden, sh.out, 12 + static_cast<std::uint64_t>(sh.hidden));
    for (Bf16Path p : available_paths()) {
      const PathScope scope(p);
      const PackedTower pt(net), po(other);
      EXPECT_EQ(pt.layer(0).hw, p == Bf16Path::kAvx512Bf16) << bf16_path_name(p);
      for (int N : {1, 12, 13, 24, 33, 37, 130, 216, 600}) {
        SCOPED_TRACE(std::string(bf16_path_name(p)) + " " + std::to_string(sh.in) + "-" + std::to_string(sh.hidden) +
                     "-" + std::to_string(sh.out) + " N=" + std::to_string(N));
        const auto X = random_vec(static_cast<std::size_t>(sh.in) * N, 70 + static_cast<std::uint32_t>(N));
        const std::size_t ny = static_cast<std::size_t>(sh.out) * N;
        AlignedVector<float> want(ny), want_o(ny), got(ny), got_o(ny);
        {
          const PathScope emulated(Bf16Path::kEmulated);
          tower_infer(net, X.data(), N, N, want.data(), N);
          tower_infer(other, X.data(), N, N, want_o.data(), N);
        }
        TowerActivations acts;
        tower_forward_train(net, X.data(), N, N, acts);
        for (int i = 0; i < sh.out; ++i)
          ASSERT_EQ(std::memcmp(acts.out(2) + static_cast<long>(i) * acts.ld(), want.data() + static_cast<long>(i) * N,
                                N * sizeof(float)),
                    0);
        tower_infer(net, X.data(), N, N, got.data(), N);  // on this path (AVX512-BF16: W packed for the unit)
        ASSERT_TRUE(bit_equal(got.data(), want.data(), ny)) << "tower_infer";
        for (int threads : {1, 2, 3}) {
          pt.infer(X.data(), N, N, got.data(), N, threads);
          ASSERT_TRUE(bit_equal(got.data(), want.data(), ny)) << "threads " << threads;
          const PackedJob jobs[2] = {{&pt, X.data(), N, got.data(), N}, {&po, X.data(), N, got_o.data(), N}};
          packed_infer_group(jobs, 2, N, threads);
          ASSERT_TRUE(bit_equal(got.data(), want.data(), ny)) << "group, threads " << threads;
          ASSERT_TRUE(bit_equal(got_o.data(), want_o.data(), ny)) << "group, threads " << threads;
        }
      }
    }
  }
}

TEST(Bf16Tower, CloseToFp32) {
  Mlp f32 = bf16_net(94, 128, 2, 9);
  f32.precision = Precision::kFp32;
  const Mlp b16 = [&] {
    Mlp m = f32;
    m.precision = Precision::kBf16;
    return m;
  }();
  const int N = 256;
  auto X = random_vec(static_cast<std::size_t>(94) * N, 77);
  AlignedVector<float> a(2 * N), b(2 * N);
  tower_infer(f32, X.data(), N, N, a.data(), N);
  tower_infer(b16, X.data(), N, N, b.data(), N);
  double worst = 0;
  for (int i = 0; i < 2 * N; ++i) worst = std::max(worst, std::fabs(static_cast<double>(a[i]) - b[i]));
  std::printf("[ bf16 ] 3-layer tower (94-128-128-2), max |bf16 - fp32| = %.2e\n", worst);
  EXPECT_LT(worst, 3e-2);
  EXPECT_GT(worst, 0.0);
}

TEST(Bf16Dense, BackwardMatchesFiniteDifferencesOfTheExactLayer) {
  // the gradients of a BF16 layer approximate those of the exact layer to BF16's resolution
  const int H = 16, D = 24, N = 40;
  auto W = random_vec(H * D, 61, -0.4f, 0.4f), b = random_vec(H, 62, -0.2f, 0.2f), X = random_vec(D * N, 63);
  auto G = random_vec(H * N, 64);  // L = Σ G ⊙ Y
  AlignedVector<float> Y(H * N), dY = G, dW(H * D), db(H), dX(D * N);
  const DenseShape s{D, H, N};
  dense_forward(W.data(), b.data(), s, X.data(), N, Y.data(), N, Activation::kTanh, Precision::kBf16);
  DenseGrads out{dW.data(), db.data(), dX.data(), N, false};
  dense_backward(W.data(), s, X.data(), N, Y.data(), N, dY.data(), N, Activation::kTanh, out, Precision::kBf16);
  auto loss = [&](const std::vector<double>& w, const std::vector<double>& x) {
    const std::vector<double> bd(b.begin(), b.end());
    const auto y = test::ref_dense(w.data(), bd.data(), H, D, N, x.data(), true);
    double l = 0;
    for (int i = 0; i < H * N; ++i) l += G[i] * y[static_cast<std::size_t>(i)];
    return l;
  };
  std::vector<double> w(W.begin(), W.end()), x(X.begin(), X.end());
  double worst_w = 0, worst_x = 0, scale_w = 0, scale_x = 0;
  const double h = 1e-6;
  for (int i = 0; i < H * D; i += 7) {
    auto wp = w, wm = w;
    wp[i] += h;
    wm[i] -= h;
    const double fd = (loss(wp, x) - loss(wm, x)) / (2 * h);
    worst_w = std::max(worst_w, std::fabs(fd - dW[i]));
    scale_w = std::max(scale_w, std::fabs(fd));
  }
  for (int i = 0; i < D * N; i += 11) {
    auto xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    const double fd = (loss(w, xp) - loss(w, xm)) / (2 * h);
    worst_x = std::max(worst_x, std::fabs(fd - dX[i]));
    scale_x = std::max(scale_x, std::fabs(fd));
  }
  std::printf("[ bf16 ] dense backward vs FD of the exact layer: dW %.2e, dX %.2e (relative to the largest)\n",
              worst_w / scale_w, worst_x / scale_x);
  EXPECT_LT(worst_w / scale_w, 2e-2);
  EXPECT_LT(worst_x / scale_x, 2e-2);
  // and bit for bit what the plain twin computes
  AlignedVector<float> Yp(H * N), dYp = G, dWp(H * D), dbp(H), dXp(D * N);
  dense_forward_plain(W.data(), b.data(), s, X.data(), N, Yp.data(), N, Activation::kIdentity, Precision::kBf16);
  simd::tanh_inplace(Yp.data(), H * N);
  ASSERT_TRUE(bit_equal(Yp.data(), Y.data(), Y.size()));
  DenseGrads outp{dWp.data(), dbp.data(), dXp.data(), N, false};
  dense_backward_plain(W.data(), s, X.data(), N, Y.data(), N, dYp.data(), N, Activation::kTanh, outp, Precision::kBf16);
  EXPECT_TRUE(bit_equal(dWp.data(), dW.data(), dW.size()));
  EXPECT_TRUE(bit_equal(dXp.data(), dX.data(), dX.size()));
}

}  // namespace
}  // namespace ir2l::kernels
