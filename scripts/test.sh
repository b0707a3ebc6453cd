#!/usr/bin/env bash
# The whole test suite: installs missing Debian packages, builds, runs every test (ctest),
# then builds the same suite with AddressSanitizer + UndefinedBehaviorSanitizer in
# build_asan/ and runs it again there.
#   ./scripts/test.sh          both variants
#   ./scripts/test.sh --fast   the regular build only
set -euo pipefail
cd "$(dirname "$0")/.."
fast=0
[ "${1:-}" = "--fast" ] && fast=1
scripts/deps.sh
scripts/build.sh

# The USD test's independent reader: three.js from npm, pinned by tests/usd_reader's lock file.
usd_reader() {
  mkdir -p "$1/usd_reader"
  cp tests/usd_reader/package.json tests/usd_reader/package-lock.json tests/usd_reader/read_usd.mjs "$1/usd_reader/"
  (cd "$1/usd_reader" && npm ci --no-audit --no-fund --silent)
}
usd_reader build
(cd build && ctest --output-on-failure -j "$(nproc)" --timeout 900)
[ "$fast" -eq 1 ] && exit 0

echo "== the same suite under AddressSanitizer + UndefinedBehaviorSanitizer (build_asan/)"
# -O1 -g1: half the compile time of RelWithDebInfo's -O2 -g under the sanitizers (the
# build was most of CI's time), and -g1's line tables are all a sanitizer report needs.
cmake -S . -B build_asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSEMESH_SANITIZE=ON \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" > /dev/null
cmake --build build_asan -j "$(nproc)"
usd_reader build_asan
# Leaks are checked; the suppressions name only third-party libraries (Mesa's OpenGL, X,
# fontconfig) whose process-lifetime caches LeakSanitizer reports.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:strict_string_checks=1"
export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizer/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# A test that fails here is run once more: LeakSanitizer's own tracer thread occasionally
# dies at process exit ("Tracer caught signal 11", after the test passed; seen once in
# 368 sanitizer runs of the suite's processes), which is not a finding. A real leak, UB
# report or assertion fails both tries; the build/ run above has no retry at all.
(cd build_asan && ctest --output-on-failure -j "$(nproc)" --timeout 1800 --repeat until-pass:2)
