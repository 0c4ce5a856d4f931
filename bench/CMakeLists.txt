# Benchmarks (Google Benchmark); each prints its figures.

# Stereo stage at 720×540, 128 disparities: matcher against confidence + depth (plain main, JSON).
add_executable(stereo_bench stereo_bench.cc)
target_link_libraries(stereo_bench PRIVATE confmap benchmark::benchmark)
target_compile_definitions(stereo_bench PRIVATE CONFMAP_OPENCV_SAMPLES_DIR="${CONFMAP_OPENCV_SAMPLES_DIR}")
