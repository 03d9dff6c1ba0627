# Test-only plugins for tests/cli/plugin_loading.py and the dimension case of bad_scenes.py.
# Every one lands in its own directory under MODMD_CLI_PLUGIN_ROOT (in the build tree, never in
# the built-in plugin directory), so a test chooses exactly which ones are in the search path
# through MODMD_PLUGIN_PATH or [plugins] path.
set(root ${MODMD_CLI_PLUGIN_ROOT})

# (a) ABI mismatch: modmd_plugin_abi() returns MODMD_ABI_VERSION + 1000.
modmd_add_plugin(NAME abi-mismatch SOURCES abi_mismatch.cpp OUTPUT_DIRECTORY ${root}/abi)

# (b) One plugin name in two directories: the same source built twice. modmd_add_plugin names
# its target after NAME, so the second copy gets another NAME and its file is renamed back.
modmd_add_plugin(NAME dup-force SOURCES dup_force.cpp OUTPUT_DIRECTORY ${root}/dup-a)
modmd_add_plugin(NAME dup-force-copy SOURCES dup_force.cpp OUTPUT_DIRECTORY ${root}/dup-b)
set_target_properties(modmd-plugin-dup-force-copy PROPERTIES OUTPUT_NAME modmd-dup-force)

# The same source once more under a file name that does not match its manifest ('dup-force').
modmd_add_plugin(NAME renamed SOURCES dup_force.cpp OUTPUT_DIRECTORY ${root}/renamed)

# (c) Broken libraries: modmd-broken.so is not an ELF file at all; modmd-nosym.so is a valid
# shared library without the modmd entry points.
file(MAKE_DIRECTORY ${root}/broken)
file(WRITE ${root}/broken/modmd-broken.so "this is not an ELF shared library, just text\n")
add_library(modmd-cli-nosym MODULE nosym.cpp)
set_target_properties(modmd-cli-nosym PROPERTIES OUTPUT_NAME modmd-nosym PREFIX ""
  LIBRARY_OUTPUT_DIRECTORY ${root}/broken)

# A force that exists only in 3D (no built-in plugin lacks a dimension).
modmd_add_plugin(NAME only-3d SOURCES only_3d.cpp OUTPUT_DIRECTORY ${root}/only-3d)

# Deliberately bad plugins (tests/cli/bad_plugins.py): a force and a thermostat that throw,
# return NaN, read a field they did not declare or (the force) call exit(0), from a chosen step on.
modmd_add_plugin(NAME misbehaving-force SOURCES misbehaving.cpp OUTPUT_DIRECTORY ${root}/misbehaving)
modmd_add_plugin(NAME misbehaving-thermostat SOURCES misbehaving.cpp OUTPUT_DIRECTORY ${root}/misbehaving)
target_compile_definitions(modmd-plugin-misbehaving-thermostat PRIVATE MODMD_MISBEHAVING_THERMOSTAT)

# Plugins that crash, abort, hang or call exit(0) while their library is loaded (a static
# initializer), all in one directory: tests/cli/plugin_loading.py lists and describes around
# them and runs scenes that name them.
set(hostile_targets "")
set(hostile_number 1)
foreach(mode crash abort hang exit)
  modmd_add_plugin(NAME hostile-${mode} SOURCES hostile.cpp OUTPUT_DIRECTORY ${root}/hostile)
  target_compile_definitions(modmd-plugin-hostile-${mode} PRIVATE MODMD_HOSTILE=${hostile_number})
  list(APPEND hostile_targets modmd-plugin-hostile-${mode})
  math(EXPR hostile_number "${hostile_number} + 1")
endforeach()

add_custom_target(modmd-cli-test-plugins DEPENDS modmd-plugin-abi-mismatch modmd-plugin-dup-force
  modmd-plugin-dup-force-copy modmd-plugin-renamed modmd-cli-nosym modmd-plugin-only-3d
  modmd-plugin-misbehaving-force modmd-plugin-misbehaving-thermostat ${hostile_targets})
