#!/usr/bin/env bash
# Builds the libFuzzer harnesses (tests/fuzz) with clang in build-fuzz (the normal build is not
# touched) and fuzzes one harness, its corpus in tests/fuzz/corpus/<harness>.
#   scripts/fuzz.sh build                      configure and build build-fuzz only
#   scripts/fuzz.sh scene|xyz|h5md [seconds]   fuzz one harness (default 300 s, one job); new
#                                              inputs go to build-fuzz/new-corpus/<harness>,
#                                              crashes to build-fuzz/crashes/<harness>
#   scripts/fuzz.sh merge scene|xyz|h5md       minimize: add the new inputs that cover new edges
#                                              to the corpus
# Harnesses: scene (load_scene_text + --set overrides + instantiation), xyz and h5md (the
# readers of the from-file initializer).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$root/build-fuzz
jobs=${MODMD_FUZZ_BUILD_JOBS:-2}

configure() {
  "$root/scripts/install-deps.sh"
  local flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fsanitize=fuzzer-no-link -g -O1 -fno-omit-frame-pointer"
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS_RELWITHDEBINFO="" \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="" -DMODMD_FUZZ=ON >"$build.configure.log" 2>&1 ||
    { cat "$build.configure.log"; exit 1; }
  cmake --build "$build" -j "$jobs" --target modmd-fuzzers
  # The plugins the scene harness loads; one that does not build is left out (and reported).
  cmake --build "$build" -j "$jobs" --target modmd-fuzz-plugins -- -k 0 >"$build/plugins-build.log" 2>&1 ||
    echo "warning: some plugins did not build (see $build/plugins-build.log); scenes naming them get a diagnostic" >&2
}

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
case "${1:-}" in
  build) configure ;;
  scene|xyz|h5md)
    h=$1; secs=${2:-300}
    configure
    corpus=$root/tests/fuzz/corpus/$h
    mkdir -p "$build/new-corpus/$h" "$build/crashes/$h" "$corpus"
    cd "$build/crashes/$h"
    "$build/bin/fuzz_$h" -max_total_time="$secs" -jobs=1 -workers=1 -timeout=10 -rss_limit_mb=2048 \
      -max_len=4096 -artifact_prefix="$build/crashes/$h/" -print_final_stats=1 \
      "$build/new-corpus/$h" "$corpus"
    ;;
  merge)
    h=$2
    corpus=$root/tests/fuzz/corpus/$h
    tmp=$build/merged-$h
    rm -rf "$tmp"; mkdir -p "$tmp"
    # -use_counters=0: keep the inputs that add coverage edges (a few hundred files, not thousands)
    "$build/bin/fuzz_$h" -merge=1 -use_counters=0 -timeout=10 -rss_limit_mb=2048 "$tmp" "$corpus" "$build/new-corpus/$h"
    # The named files (seeds, regression inputs) stay; the merged ones not among them are added.
    known=$(for f in "$corpus"/*; do sha1sum <"$f" | cut -c1-40; done)
    added=0
    for f in "$tmp"/*; do
      s=$(sha1sum <"$f" | cut -c1-40)
      grep -qx "$s" <<<"$known" || { cp "$f" "$corpus/$s"; added=$((added + 1)); }
    done
    echo "$h: $added inputs added to $corpus ($(ls "$corpus" | wc -l) files)"
    ;;
  *) sed -n '2,12p' "$0"; exit 2 ;;
esac
