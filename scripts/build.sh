#!/usr/bin/env bash
# Configures (preset "default": Release, portable, build/) and builds modmd.
set -euo pipefail
cd "$(dirname "$0")/.."
"$(dirname "$0")/install-deps.sh"
cmake --preset default >/dev/null
cmake --build --preset default -j "$(nproc)"
