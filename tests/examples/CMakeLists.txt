# Every example scene must stay valid (the scene format is a contract the examples rely on).
# Sweep files (a top-level `scene = "..."` key naming their base scene) are not scenes: the
# sweep tests (tests/sweep) cover them, and their base scene is validated here.
file(GLOB example_scenes ${PROJECT_SOURCE_DIR}/examples/*.toml)
foreach(scene ${example_scenes})
  get_filename_component(name ${scene} NAME_WE)
  file(STRINGS ${scene} sweep_key REGEX "^scene *= *\"")
  if(sweep_key)
    continue()
  endif()
  add_test(NAME examples.validate.${name} COMMAND $<TARGET_FILE:modmd> validate ${scene})
endforeach()
# The built-in default scene runs to completion and leaves a complete output file.
add_test(NAME examples.default-scene
  COMMAND ${CMAKE_COMMAND} -E chdir ${CMAKE_CURRENT_BINARY_DIR}
          ${MODMD_TEST_PYTHON} -c "import subprocess, h5py, os\nif os.path.exists('modmd-default.h5'): os.remove('modmd-default.h5')\nsubprocess.run(['$<TARGET_FILE:modmd>', 'run', '-q'], check=True)\nf = h5py.File('modmd-default.h5', 'r')\nassert f.attrs['complete'] == 1\nassert f['observables/total_energy/value'].shape == (21,)\nprint('default scene ok')")
