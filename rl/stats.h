// Two-sample statistics for comparing methods over seeds (summary.json's "statistics" block,
// analysis/compare_methods.py computes the same): the two-sided Mann–Whitney U test with its exact
// p-value (ties handled by mid-ranks: the exact permutation distribution of the rank sum given the
// ties) and Cliff's delta (= the rank-biserial correlation).
#pragma once

#include <vector>

namespace ir2l::rl {

struct MannWhitney {
  double u = 0;             // U of x: #(x > y) + 0.5 #(x == y) over all pairs
  double p_value = 1;       // two-sided: P(|U − nm/2| >= |u − nm/2|) under exchangeability
  bool exact = true;        // exact permutation distribution (false: normal approximation, n + m > 400)
  double cliffs_delta = 0;  // P(x > y) − P(x < y) = 2u/(nm) − 1, in [−1, 1]; 0 when a sample is empty
};

// x and y may be empty (then u = 0, p = 1, delta = 0); NaNs are not allowed (std::invalid_argument)
MannWhitney mann_whitney_u(const std::vector<double>& x, const std::vector<double>& y);

// the plain twin: enumerates every split of the pooled sample (tests; n + m <= 20)
MannWhitney mann_whitney_u_enumerated(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace ir2l::rl
