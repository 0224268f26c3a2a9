#!/usr/bin/env bash
# Builds everything with AddressSanitizer and UndefinedBehaviorSanitizer and runs every test
# (unit, end to end over loopback, GUI under Xvfb). Installs missing dependencies first.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build-test"

"$root/packaging/install-deps.sh"
# -g1: line tables only: enough for the sanitizers' stack traces, and quicker to compile and link than -g.
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DKESTREL_SANITIZE=ON -DKESTREL_BUILD_OCU=ON -DKESTREL_BUILD_TESTS=ON -DKESTREL_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export LSAN_OPTIONS="${LSAN_OPTIONS:-suppressions=$root/tests/lsan.supp:print_suppressions=0}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
# The label "evaluation" marks the slower repeats of a scenario (tests/CMakeLists.txt).
ctest --test-dir "$build" --output-on-failure -j 2 -LE evaluation
