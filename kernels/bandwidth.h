// Measured memory bandwidth of this machine: a STREAM-style triad a[i] = b[i] + s * c[i] over
// arrays far larger than the caches, all threads, median of repeats. Counts 3 x 4 bytes per element
// (two reads, one write; write-allocate traffic not counted, as STREAM reports it).
#pragma once

namespace ir2l::kernels {

struct BandwidthResult {
  int threads = 0;
  double gbytes_per_s = 0;  // the median of the repeats
  double array_mib = 0;
  double lowest_gbytes_per_s = 0, highest_gbytes_per_s = 0;  // the slowest and the fastest repeat
};

BandwidthResult measure_memory_bandwidth(int threads, double array_mib = 256, int repeats = 5);

}  // namespace ir2l::kernels
