// The box's floor friction (step_box, MODEL.md §3.4) against an independent solution of the same
// problem: one substep's velocity is the minimiser of
//   f(v) = |v - v0|^2_M / 2 + sum_i cap |slip_i(v)|   (cap = mu m g h / 20, 20 footprint points),
// the maximum-dissipation (Coulomb) impulses. The reference here minimises it in double precision
// by damped Newton on a smoothed f (|s| -> sqrt(|s|^2 + eps^2), eps driven to 1e-13 m/s), which
// knows nothing of step_box's stick test, Newton passes, pivot solve and Gauss-Seidel fallback.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>

#include "sim/contacts.h"

namespace ir2l::sim {
namespace {

constexpr float kH = 0.002f;
constexpr float kG = 9.81f;

struct Problem {
  std::array<double, 20> px{}, py{};  // footprint points, box frame
  double m = 0, inertia = 0, cap = 0;
};

// The footprint of MODEL.md §3.4: the corners of the central square and of the four corner columns.
Problem make_problem(const BoxModel& bm) {
  Problem p;
  const double h = bm.half_size_m, o = bm.column_offset_m, ch = bm.column_half_size_m;
  const double sx[4] = {1, -1, -1, 1}, sy[4] = {1, 1, -1, -1};
  for (int k = 0; k < 4; ++k) {
    p.px[static_cast<size_t>(k)] = sx[k] * h;
    p.py[static_cast<size_t>(k)] = sy[k] * h;
  }
  for (int q = 0; q < 4; ++q) {
    for (int k = 0; k < 4; ++k) {
      p.px[static_cast<size_t>(4 + 4 * q + k)] = sx[q] * o + sx[k] * ch;
      p.py[static_cast<size_t>(4 + 4 * q + k)] = sy[q] * o + sy[k] * ch;
    }
  }
  p.m = bm.mass_kg;
  p.inertia = bm.yaw_inertia_kgm2;
  p.cap = static_cast<double>(bm.floor_friction) * p.m * static_cast<double>(kG) / 20.0 * static_cast<double>(kH);
  return p;
}

using V3 = std::array<double, 3>;

double smoothed_f(const Problem& p, const V3& v0, const V3& v, double eps) {
  double r = 0.5 * (p.m * ((v[0] - v0[0]) * (v[0] - v0[0]) + (v[1] - v0[1]) * (v[1] - v0[1])) +
                    p.inertia * (v[2] - v0[2]) * (v[2] - v0[2]));
  for (size_t i = 0; i < 20; ++i) {
    const double sx = v[0] - v[2] * p.py[i], sy = v[1] + v[2] * p.px[i];
    r += p.cap * std::sqrt(sx * sx + sy * sy + eps * eps);
  }
  return r;
}

// Minimiser of f (box frame velocities), by damped Newton with backtracking on smoothed f.
V3 reference_minimiser(const Problem& p, const V3& v0) {
  V3 v = v0;
  for (double eps = 1e-3; eps >= 1e-13; eps *= 0.1) {
    for (int it = 0; it < 100; ++it) {
      double g[3] = {p.m * (v[0] - v0[0]), p.m * (v[1] - v0[1]), p.inertia * (v[2] - v0[2])};
      double hm[3][3] = {{p.m, 0, 0}, {0, p.m, 0}, {0, 0, p.inertia}};
      for (size_t i = 0; i < 20; ++i) {
        const double sx = v[0] - v[2] * p.py[i], sy = v[1] + v[2] * p.px[i];
        const double q = std::sqrt(sx * sx + sy * sy + eps * eps);
        // slip = J v with J = [[1, 0, -y], [0, 1, x]]; d/dv cap q = cap J^T s / q
        const double j[2][3] = {{1, 0, -p.py[i]}, {0, 1, p.px[i]}};
        const double s[2] = {sx, sy};
        // Hessian of q in slip space: (I - s s^T / q^2) / q
        const double hs[2][2] = {{(1 - sx * sx / (q * q)) / q, -sx * sy / (q * q * q)},
                                 {-sx * sy / (q * q * q), (1 - sy * sy / (q * q)) / q}};
        for (int a = 0; a < 3; ++a) {
          g[a] += p.cap * (j[0][a] * s[0] + j[1][a] * s[1]) / q;
          for (int b = 0; b < 3; ++b) {
            double t = 0;
            for (int k = 0; k < 2; ++k)
              for (int l = 0; l < 2; ++l) t += j[k][a] * hs[k][l] * j[l][b];
            hm[a][b] += p.cap * t;
          }
        }
      }
      // solve hm d = -g (Cramer)
      const double det = hm[0][0] * (hm[1][1] * hm[2][2] - hm[1][2] * hm[2][1]) -
                         hm[0][1] * (hm[1][0] * hm[2][2] - hm[1][2] * hm[2][0]) +
                         hm[0][2] * (hm[1][0] * hm[2][1] - hm[1][1] * hm[2][0]);
      V3 d{};
      for (int c = 0; c < 3; ++c) {
        double mm[3][3];
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) mm[a][b] = b == c ? -g[a] : hm[a][b];
        d[static_cast<size_t>(c)] = (mm[0][0] * (mm[1][1] * mm[2][2] - mm[1][2] * mm[2][1]) -
                                     mm[0][1] * (mm[1][0] * mm[2][2] - mm[1][2] * mm[2][0]) +
                                     mm[0][2] * (mm[1][0] * mm[2][1] - mm[1][1] * mm[2][0])) /
                                    det;
      }
      const double f0 = smoothed_f(p, v0, v, eps);
      double t = 1.0;
      V3 next = v;
      for (int ls = 0; ls < 60; ++ls, t *= 0.5) {
        for (size_t a = 0; a < 3; ++a) next[a] = v[a] + t * d[a];
        if (smoothed_f(p, v0, next, eps) <= f0) break;
      }
      const double step = std::abs(next[0] - v[0]) + std::abs(next[1] - v[1]) + 0.3 * std::abs(next[2] - v[2]);
      v = next;
      if (step < 1e-16) break;
    }
  }
  return v;
}

double min_slip(const Problem& p, const V3& v, double* max_slip) {
  double lo = 1e300, hi = 0;
  for (size_t i = 0; i < 20; ++i) {
    const double s = std::hypot(v[0] - v[2] * p.py[i], v[1] + v[2] * p.px[i]);
    lo = std::min(lo, s);
    hi = std::max(hi, s);
  }
  *max_slip = hi;
  return lo;
}

// Random sliding and spinning boxes, one substep each, against the reference. The velocities are
// drawn so that all three kinds of minimiser occur: every point slipping, one point at rest (the
// box pivots about it), and the box stopping; half the draws turn about a footprint point.
// * Sliding and pivoting boxes (step_box's damped Newton passes and exact pivot solve): 2e-6 m/s on
//   the centre's velocity and 2e-5 rad/s on the spin (float solutions of velocities ~0.01-1 m/s;
//   measured worst 8.2e-8 m/s and 3.4e-7 rad/s). The Newton-then-Gauss-Seidel of 77e37d1
//   missed this on ~55 of the pivoting and ~70 of the sliding cases, by up to 2.6e-4 m/s.
// * Nearly stopping boxes (no point faster than mu g h, the speed one substep of friction takes)
//   and nearly pivoting ones (a point under 1 % of the fastest) can still end in Gauss-Seidel's
//   8 sweeps: 1e-3 m/s and 6e-3 rad/s (measured 5.5e-4 and 3.0e-3, over 543 such cases).
// * A stopping box is solved by Gauss-Seidel, approximately: its result must be slower than
//   2e-3 m/s and 7e-3 rad/s (measured 1.2e-3 and 3.3e-3 over 355 cases; it then stops a substep
//   later).
// Each class must occur often (at least 400 nearly stopping or pivoting, 250 stopping), so a change
// of the draw cannot leave a tolerance without cases.
TEST(BoxFriction, StepBoxVelocityIsTheCoulombMinimiser) {
  const BoxModel bm;
  const Problem p = make_problem(bm);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double mu_g_h = static_cast<double>(bm.floor_friction * kG * kH);
  int sliding = 0, pivoting = 0, stopping = 0, near = 0;
  double worst_v = 0, worst_w = 0, worst_near_v = 0, worst_near_w = 0, worst_stop_v = 0, worst_stop_w = 0;
  for (int k = 0; k < 3000; ++k) {
    const double scale = std::pow(10.0, -1.8 + 1.6 * (u(rng) + 1) / 2);  // 0.016 .. 0.63 m/s
    const float yaw = static_cast<float>(3.14159 * u(rng));
    V3 v0{scale * u(rng), scale * u(rng), 8.0 * scale * u(rng)};  // box frame
    if (k % 2 == 1) {  // turning about a footprint point, perturbed: where pivots occur
      const auto j = static_cast<size_t>(std::uniform_int_distribution<int>(0, 19)(rng));
      const double w0 = 4.0 * scale * u(rng);
      v0 = V3{w0 * p.py[j] + 0.02 * scale * u(rng), -w0 * p.px[j] + 0.02 * scale * u(rng), w0};
    }
    const double c = std::cos(static_cast<double>(yaw)), s = std::sin(static_cast<double>(yaw));
    BoxBody box{0.3f,
                -0.2f,
                yaw,
                static_cast<float>(c * v0[0] - s * v0[1]),
                static_cast<float>(s * v0[0] + c * v0[1]),
                static_cast<float>(v0[2])};
    // the reference starts from exactly the float state step_box sees
    const V3 v0f{c * static_cast<double>(box.vx) + s * static_cast<double>(box.vy),
                 -s * static_cast<double>(box.vx) + c * static_cast<double>(box.vy), static_cast<double>(box.wz)};
    const V3 ref = reference_minimiser(p, v0f);
    step_box(bm, kG, box, kH);
    const V3 got{c * static_cast<double>(box.vx) + s * static_cast<double>(box.vy),
                 -s * static_cast<double>(box.vx) + c * static_cast<double>(box.vy), static_cast<double>(box.wz)};
    const double dv = std::hypot(got[0] - ref[0], got[1] - ref[1]), dw = std::abs(got[2] - ref[2]);
    const double ref_speed = std::hypot(ref[0], ref[1]);
    if (ref_speed < 1e-9 && std::abs(ref[2]) < 1e-8) {  // the box stops
      ++stopping;
      worst_stop_v = std::max(worst_stop_v, std::hypot(got[0], got[1]));
      worst_stop_w = std::max(worst_stop_w, std::abs(got[2]));
      EXPECT_LT(std::hypot(got[0], got[1]), 2e-3) << "case " << k;
      EXPECT_LT(std::abs(got[2]), 7e-3) << "case " << k;
      continue;
    }
    // step_box zeroes a speed below 1e-4 m/s and a spin below 1e-3 rad/s: skip where that applies
    if (ref_speed < 2e-4 || std::abs(ref[2]) < 2e-3) continue;
    double hi = 0;
    const double lo = min_slip(p, ref, &hi);
    const bool pivot = lo < 1e-9 * hi;
    // nearly stopping (no point faster than the speed friction takes in one substep, mu g h), or
    // nearly pivoting (a point slipping at under 1 % of the fastest)
    if (hi < mu_g_h || (!pivot && lo < 0.01 * hi)) {
      ++near;
      worst_near_v = std::max(worst_near_v, dv);
      worst_near_w = std::max(worst_near_w, dw);
      EXPECT_LT(dv, 1e-3) << "case " << k << " (nearly stopping or pivoting)";
      EXPECT_LT(dw, 6e-3) << "case " << k << " (nearly stopping or pivoting)";
      continue;
    }
    ++(pivot ? pivoting : sliding);
    worst_v = std::max(worst_v, dv);
    worst_w = std::max(worst_w, dw);
    EXPECT_LT(dv, 2e-6) << "case " << k << (pivot ? " (pivoting)" : " (sliding)");
    EXPECT_LT(dw, 2e-5) << "case " << k << (pivot ? " (pivoting)" : " (sliding)");
  }
  std::printf("[ measured ] sliding %d, pivoting %d: worst |dv| %.2e m/s, |dw| %.2e rad/s\n", sliding, pivoting,
              worst_v, worst_w);
  std::printf("[ measured ] nearly stopping or pivoting %d: worst |dv| %.2e m/s, |dw| %.2e rad/s\n", near, worst_near_v,
              worst_near_w);
  std::printf("[ measured ] stopping %d: fastest result %.2e m/s, %.2e rad/s\n", stopping, worst_stop_v, worst_stop_w);
  // the draw must exercise both exact paths
  EXPECT_GT(sliding, 500);
  EXPECT_GT(pivoting, 50);
  EXPECT_GE(near, 400);
  EXPECT_GE(stopping, 250);
}

}  // namespace
}  // namespace ir2l::sim
