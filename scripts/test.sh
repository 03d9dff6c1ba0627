#!/usr/bin/env bash
# The test suite: install what is missing, build, and run every test not labelled "long".
#   scripts/test.sh            default suite (a few minutes on 2 cores)
#   scripts/test.sh --long     also the long validation runs
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/build.sh"
cd "$root"
if [ "${1:-}" = "--long" ]; then
  ctest --test-dir build --output-on-failure -j 2
else
  ctest --preset default -j 2
fi
