# Benchmarks (Google Benchmark); each prints its figures as counters. Release builds only.
add_library(confmap_bench_support STATIC tank_sequence.cc)
target_link_libraries(confmap_bench_support PUBLIC confmap)

add_executable(tsdf_bench tsdf_bench.cc)
target_link_libraries(tsdf_bench PRIVATE confmap_bench_support benchmark::benchmark)

# Stereo stage at 720×540, 128 disparities: matcher against confidence + depth (plain main, JSON).
add_executable(stereo_bench stereo_bench.cc)
target_link_libraries(stereo_bench PRIVATE confmap benchmark::benchmark)
target_compile_definitions(stereo_bench PRIVATE CONFMAP_OPENCV_SAMPLES_DIR="${CONFMAP_OPENCV_SAMPLES_DIR}")

# RAFT-Stereo inference, realtime/7 and default/32 iterations at 640×480 and 720×544 (plain main, JSON).
if(CONFMAP_WITH_TORCH)
  add_executable(raft_bench raft_bench.cc)
  target_link_libraries(raft_bench PRIVATE confmap)
  target_compile_definitions(raft_bench PRIVATE CONFMAP_OPENCV_SAMPLES_DIR="${CONFMAP_OPENCV_SAMPLES_DIR}")
endif()

# ESDF at 5 cm, 2 m: free-space allocation per frame, batch and incremental ESDF (both variants).
add_executable(esdf_bench esdf_bench.cc)
target_link_libraries(esdf_bench PRIVATE confmap_bench_support benchmark::benchmark)

# The whole pipeline on a simulated 720×540 tank lap: ms per frame per stage, frames/s (plain main, JSON).
add_executable(pipeline_bench pipeline_bench.cc)
target_link_libraries(pipeline_bench PRIVATE confmap)

# The simulator: one 720×540 tank stereo pair on 1 and 2 threads.
add_executable(render_bench render_bench.cc)
target_link_libraries(render_bench PRIVATE confmap benchmark::benchmark)

# A long dive under a memory cap: RSS and the map's blocks in memory and spilled, sampled over time.
add_executable(soak_bench soak_bench.cc)
target_link_libraries(soak_bench PRIVATE confmap)

# confmap's TSDF against Open3D's VoxelBlockGrid on the same noisy depth, one thread each; built
# where Debian's libopen3d-dev is installed (scripts/install-deps.sh installs it).
find_package(Open3D QUIET)
if(Open3D_FOUND)
  add_executable(tsdf_peer_bench tsdf_peer_bench.cc)
  target_link_libraries(tsdf_peer_bench PRIVATE confmap_bench_support Open3D::Open3D)
else()
  message(STATUS "Open3D not found: bench/tsdf_peer_bench is not built")
endif()
