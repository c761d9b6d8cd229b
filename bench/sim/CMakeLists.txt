# benchmarks for sim/
