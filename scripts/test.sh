#!/usr/bin/env bash
# The whole test suite: installs missing Debian packages, builds, runs every test (ctest).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
scripts/build.sh
cd build
ctest --output-on-failure -j "$(nproc)" --timeout 900
