#!/usr/bin/env bash
# Replays the fuzz corpus (tests/fuzz/corpus/<harness>) under AddressSanitizer (with
# LeakSanitizer) and UndefinedBehaviorSanitizer: builds the replay drivers, the core and the
# plugins with g++ -fsanitize=address,undefined in build-asan (its own build directory; the
# normal build is not touched) and runs the CTests fuzz.replay.*. Fails on a crash, a sanitizer
# report (leaks included), an uncaught exception or a hang (CTest timeout).
#   scripts/sanitize.sh            every plugin the scene corpus names
#   scripts/sanitize.sh --quick    without cell-list (its CGAL code takes most of the build time;
#                                  what CI runs)
set -euo pipefail
skip=""
[ "${1:-}" = "--quick" ] && skip="cell-list"
root=$(cd "$(dirname "$0")/.." && pwd)
build=$root/build-asan
jobs=${MODMD_SANITIZE_JOBS:-2}
"$root/scripts/install-deps.sh"
mkdir -p "$build"
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_C_COMPILER=gcc -DCMAKE_CXX_COMPILER=g++ \
  -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS_DEBUG="" -DCMAKE_CXX_FLAGS_DEBUG="" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_MODULE_LINKER_FLAGS="-fsanitize=address,undefined" -DMODMD_FUZZ_SKIP_PLUGINS="$skip" \
  >"$build/configure.log" 2>&1 ||
  { cat "$build/configure.log"; exit 1; }
cmake --build "$build" -j "$jobs" --target modmd-fuzz-replay
# The plugins the scene corpus names (tests/fuzz/CMakeLists.txt); one that does not build is left out.
cmake --build "$build" -j "$jobs" --target modmd-fuzz-corpus-plugins -- -k 0 >"$build/plugins-build.log" 2>&1 ||
    echo "warning: some plugins did not build (see $build/plugins-build.log); scenes naming them get a diagnostic" >&2
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir "$build" -R '^fuzz\.replay\.' --output-on-failure -j "$jobs"
