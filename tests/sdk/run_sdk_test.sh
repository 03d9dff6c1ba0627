#!/usr/bin/env bash
# SDK round trip (see CMakeLists.txt next to this file).
# usage: run_sdk_test.sh <cmake> <ctest> <modmd build dir> <modmd source dir> <work dir>
#                        <python> <config> <c++ compiler> <make program>
set -euo pipefail

cmake_bin=$1 ctest_bin=$2 build_dir=$3 src_dir=$4 work=$5 python=$6 config=${7:-Release} cxx=${8:-}
make_program=${9:-}

# Clean scratch area; nothing from the caller's environment may point modmd at other plugins.
rm -rf "$work"
mkdir -p "$work"
unset MODMD_PLUGIN_PATH
prefix=$work/prefix
plugin_build=$work/plugin-build
example=$src_dir/examples/third-party-plugin

step() { printf '\n==== %s\n' "$*"; }
fail() { printf 'FAIL: %s\n' "$*" >&2; exit 1; }
# expect_status <status> <command...>: runs the command, which must exit with <status>;
# its stdout+stderr are left in $work/last.out.
expect_status() {
  local want=$1 rc=0
  shift
  "$@" >"$work/last.out" 2>&1 || rc=$?
  cat "$work/last.out"
  [[ $rc == "$want" ]] || fail "expected exit status $want, got $rc: $*"
}
contains() { grep -qF -- "$2" "$1" || fail "$1 does not contain: $2"; }
real() { readlink -f -- "$1"; }

# ---- 1. install --------------------------------------------------------------------------
step "cmake --install $build_dir --prefix $prefix"
"$cmake_bin" --install "$build_dir" --prefix "$prefix" --config "$config" >"$work/install.log" \
  || { cat "$work/install.log"; fail "cmake --install failed"; }
for f in bin/modmd lib/libmodmd_core.so include/modmd/plugin.hpp include/modmd/component.hpp \
         include/modmd/params.hpp include/modmd/abi.hpp lib/cmake/modmd/modmdConfig.cmake \
         lib/cmake/modmd/modmdConfigVersion.cmake lib/cmake/modmd/modmdTargets.cmake \
         lib/cmake/modmd/modmdPlugin.cmake; do
  [[ -e $prefix/$f ]] || fail "not installed: $prefix/$f"
done
mapfile -t builtin < <(cd "$prefix/lib/modmd/plugins" && ls modmd-*.so)
(( ${#builtin[@]} > 0 )) || fail "no plugins installed in $prefix/lib/modmd/plugins"
echo "installed ${#builtin[@]} built-in plugins: ${builtin[*]}"
[[ ! -e $prefix/lib/modmd/plugins/modmd-constant-force.so ]] || fail "the example plugin is a built-in?"

# ---- 2. the installed binaries resolve the installed core (RPATH), not the build tree's ---------
step "RPATH of the installed modmd and plugins"
want_core=$(real "$prefix/lib/libmodmd_core.so")
resolved_core() {  # the libmodmd_core.so the dynamic linker picks for $1 ("not found" if none)
  env -u LD_LIBRARY_PATH ldd "$1" | awk '$1 == "libmodmd_core.so" { print ($3 == "not" ? "not found" : $3) }'
}
for bin in "$prefix/bin/modmd" "$prefix"/lib/modmd/plugins/modmd-*.so; do
  got=$(resolved_core "$bin")
  [[ -n $got && -e $got && $(real "$got") == "$want_core" ]] \
    || fail "$bin resolves libmodmd_core.so to '${got:-nothing}', expected $want_core (RPATH)"
done
echo "all resolve libmodmd_core.so to $want_core"
env -u LD_LIBRARY_PATH "$prefix/bin/modmd" --version

# ---- 3. the installed modmd finds its built-in plugins in <prefix>/lib/modmd/plugins -------
step "modmd plugins (installed, no MODMD_PLUGIN_PATH)"
"$prefix/bin/modmd" plugins >"$work/plugins0.out" 2>"$work/plugins0.err"
cat "$work/plugins0.out" "$work/plugins0.err"
[[ ! -s $work/plugins0.err ]] || fail "modmd plugins reported problems with the installed plugins"
listed=$(($(wc -l <"$work/plugins0.out") - 1))
(( listed == ${#builtin[@]} )) || fail "modmd plugins lists $listed plugins, ${#builtin[@]} are installed"
while read -r name _ _ _ rest; do
  file=${rest##* }
  [[ $(real "$file") == $(real "$prefix/lib/modmd/plugins")/modmd-$name.so ]] \
    || fail "built-in plugin $name loaded from $file, not from $prefix/lib/modmd/plugins"
done < <(tail -n +2 "$work/plugins0.out")
expect_status 2 "$prefix/bin/modmd" describe constant-force
contains "$work/last.out" "no plugin called 'constant-force'"

# ---- 4. configure and build the example against the installed package ----------------------
step "configure $example against $prefix"
gen_args=(-G Ninja)
[[ $make_program == *ninja* ]] && gen_args+=("-DCMAKE_MAKE_PROGRAM=$make_program")
[[ -n $cxx ]] && gen_args+=("-DCMAKE_CXX_COMPILER=$cxx")
"$cmake_bin" -S "$example" -B "$plugin_build" "${gen_args[@]}" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE="$config" -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
modmd_dir=$(sed -n 's/^modmd_DIR:[A-Z]*=//p' "$plugin_build/CMakeCache.txt")
[[ $(real "$modmd_dir") == $(real "$prefix/lib/cmake/modmd") ]] \
  || fail "find_package(modmd) used $modmd_dir, not the installed package in $prefix"
step "build the example"
"$cmake_bin" --build "$plugin_build" --verbose
so=$plugin_build/modmd-constant-force.so
[[ -f $so ]] || fail "modmd_add_plugin did not produce $so"
nm -D --defined-only "$so" >"$work/exports.txt"
for sym in modmd_plugin_abi modmd_plugin_manifest; do
  grep -qE " T $sym\$" "$work/exports.txt" || fail "$so does not export $sym"
done
echo "exports: $(awk '$2 == "T" { print $3 }' "$work/exports.txt" | tr '\n' ' ')"
step "the example's own test (host API: load_scene_text + Simulation)"
"$ctest_bin" --test-dir "$plugin_build" --output-on-failure -V

# ---- 5. the installed modmd loads it through MODMD_PLUGIN_PATH -------------------------------
export MODMD_PLUGIN_PATH=$plugin_build
step "MODMD_PLUGIN_PATH=$MODMD_PLUGIN_PATH modmd plugins"
"$prefix/bin/modmd" plugins >"$work/plugins1.out" 2>"$work/plugins1.err"
cat "$work/plugins1.out" "$work/plugins1.err"
[[ ! -s $work/plugins1.err ]] || fail "modmd plugins reported problems"
line=$(grep -E '^constant-force ' "$work/plugins1.out") || fail "modmd plugins does not list constant-force"
read -r name kind dims version _ <<<"$line"
[[ $kind == force && $dims == 2,3 && $version == 1.0 ]] || fail "unexpected listing: $line"
[[ $(real "${line##* }") == $(real "$so") ]] || fail "constant-force listed from ${line##* }, expected $so"
"$prefix/bin/modmd" plugins --kind force >"$work/plugins-force.out"
"$prefix/bin/modmd" plugins --kind init >"$work/plugins-init.out"
grep -qE '^constant-force ' "$work/plugins-force.out" || fail "plugins --kind force omits constant-force"
! grep -qE '^constant-force ' "$work/plugins-init.out" || fail "plugins --kind init lists constant-force"

step "modmd describe constant-force"
expect_status 0 "$prefix/bin/modmd" describe constant-force
contains "$work/last.out" "constant-force (force plugin, version 1.0, dimensions 2,3)"
grep -qE '^ +field +array of floats +\(required\) +force' "$work/last.out" \
  || fail "describe does not show the required 'field' parameter with unit force"

# ---- 6. run the example scene and check the physics ----------------------------------------
# On a copy: the scene's [plugins] path = ["build"] must not pick up an in-source build of the
# example (two plugins with one name are an error); from the copy it names $work/scene/build,
# which does not exist and is skipped.
mkdir -p "$work/scene"
cp "$example/scene.toml" "$work/scene/scene.toml"
cd "$work/scene"

step "modmd run scene.toml (as shipped: gravity along -z)"
"$prefix/bin/modmd" run scene.toml -q -o "$work/out.h5"
"$python" "$src_dir/tests/sdk/check_constant_force.py" "$work/out.h5"

step "modmd run scene.toml with a field along every axis"
"$prefix/bin/modmd" run scene.toml -q -o "$work/out-xyz.h5" --set 'force.field=[0.25, -0.5, -1.0]'
"$python" "$src_dir/tests/sdk/check_constant_force.py" "$work/out-xyz.h5"

# Without a neighbour finder the core never wraps the state, so the image counters stay 0 and
# the energy would be right even without them. brute-force rebuilds (and so wraps positions into
# the box) at every evaluation: now U = -F . x is only right with x unwrapped by the images.
step "modmd run scene.toml with positions wrapped at every step (brute-force neighbours)"
"$prefix/bin/modmd" run scene.toml -q -o "$work/out-wrapped.h5" --set neighbours.plugin=brute-force \
  --set 'force.field=[0.25, -0.5, -1.0]'
"$python" "$src_dir/tests/sdk/check_constant_force.py" "$work/out-wrapped.h5"

step "modmd run scene.toml in 2D"
"$prefix/bin/modmd" run scene.toml -q -o "$work/out-2d.h5" --set system.dimension=2 \
  --set 'box.lengths=[10.0, 10.0]' --set 'force.field=[-0.75, 0.5]'
"$python" "$src_dir/tests/sdk/check_constant_force.py" "$work/out-2d.h5"

# ---- 7. the other ways in, and the plugin's own parameter checks ---------------------------
step "[plugins] path instead of MODMD_PLUGIN_PATH"
expect_status 0 env -u MODMD_PLUGIN_PATH "$prefix/bin/modmd" validate scene.toml \
  --set 'plugins.path=["../plugin-build"]'
contains "$work/last.out" "scene.toml: valid"
expect_status 2 env -u MODMD_PLUGIN_PATH "$prefix/bin/modmd" validate scene.toml
contains "$work/last.out" "no plugin called 'constant-force'"

step "parameter validation"
expect_status 2 "$prefix/bin/modmd" validate scene.toml --set 'force.field=[1.0, 2.0]'
contains "$work/last.out" "'field' must have 3 entries"
expect_status 2 "$prefix/bin/modmd" validate scene.toml --set 'force.field=[inf, 0.0, 0.0]'
contains "$work/last.out" "'field' entries must be finite, got inf"   # every float parameter, by default
expect_status 2 "$prefix/bin/modmd" validate scene.toml --set force.strength=1.0
contains "$work/last.out" "unknown key 'strength'"

printf '\nsdk round trip: OK\n'
