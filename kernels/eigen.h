// Eigen, included with GCC 12's AVX-512 -Wmaybe-uninitialized false positive (PR 105593) silenced.
// Used only by the plain twins.
#pragma once

#include "kernels/simd.h"  // includes <immintrin.h> under the same guard first

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#include <Eigen/Core>
#pragma GCC diagnostic pop
