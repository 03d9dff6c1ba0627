#!/usr/bin/env bash
# The main job: install what is missing, build, and run a scene (default: the built-in
# Lennard-Jones demo, which writes modmd-default.h5 in the working directory).
#   scripts/run.sh [scene.toml] [modmd run options...]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/build.sh"
exec "$root/build/bin/modmd" run "$@"
