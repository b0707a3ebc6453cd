#!/usr/bin/env bash
# The whole test suite: installs missing Debian packages, builds, runs every test (ctest).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/deps.sh
scripts/build.sh
# The USD test's independent reader: three.js from npm, pinned by tests/usd_reader's lock file.
mkdir -p build/usd_reader
cp tests/usd_reader/package.json tests/usd_reader/package-lock.json tests/usd_reader/read_usd.mjs build/usd_reader/
(cd build/usd_reader && npm ci --no-audit --no-fund --silent)
cd build
ctest --output-on-failure -j "$(nproc)" --timeout 900
