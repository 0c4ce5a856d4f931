#!/usr/bin/env bash
# The sanitizer and fuzz checks (CI runs them after scripts/test.sh), from CMakePresets.json:
#  1. debug-asan: clang with ASan + UBSan (float-cast-overflow included; findings fail the test)
#     and libFuzzer. Runs every test but the suites below, the fuzz corpus replays included, then
#     fuzzes each reader for CONFMAP_FUZZ_SECONDS (default 8) from tests/fuzz/corpus/.
#  2. debug-tsan: clang with TSan, the TSDF and ESDF tests (the threaded integrators).
# libtorch, ROS and Python are off in both: they are not built with these sanitizers, so the RAFT
# checkpoint reader's corpus is replayed by the Release run only.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
jobs=$(nproc)

# Left to the Release run: the command-line suites and those that map whole simulated or real
# sequences, a minute or more each under ASan (their readers and stages are covered here by unit
# tests, replays and fuzzing).
slow='^((RunCli|FuseDepthCli|SimulateCli|EvalStereoSuiteCli|ErrorsDoc|PaperFindings|MapperAccuracy|EurocRealData|RealStereoSuite|AloePair|TsdfNoisyDepth|RaftStereo|Explore|Viewer)\.|MapTools\.ARunResumed|Mapper\.RawRig|Trajectory\.EveryFjord)'

cmake --preset debug-asan -DCONFMAP_FUZZ_SECONDS="${CONFMAP_FUZZ_SECONDS:-8}"
cmake --build --preset debug-asan -j"$jobs"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build-sanitize --output-on-failure -j"$jobs" -E "$slow"

cmake --preset debug-tsan
cmake --build --preset debug-tsan -j"$jobs" --target tsdf_test esdf_test
export TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1
build-tsan/confmap/tsdf/tsdf_test
build-tsan/confmap/esdf/esdf_test
echo "sanitize: ASan/UBSan tests, fuzzing and TSan passed"
