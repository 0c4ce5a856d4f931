# Benchmarks (Google Benchmark); each prints its figures.
