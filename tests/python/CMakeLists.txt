# The Python module (apps/python) driven by pytest with Debian's python3: scene errors, runs in
# pieces against the CLI, arrays in id order, setters, Python analyzers, the GIL and SIGINT.
add_test(NAME python.module
  COMMAND ${MODMD_TEST_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}
          --basetemp=${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(python.module PROPERTIES LABELS python TIMEOUT 300
  ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;MODMD_CLI=$<TARGET_FILE:modmd>;PYTHONDONTWRITEBYTECODE=1")

# The notebooks of examples/notebooks, executed (label long: a minute or more together).
foreach(notebook wet-granular-shear integrators-work-precision)
  add_test(NAME python.notebook.${notebook}
    COMMAND ${MODMD_TEST_PYTHON} -m nbconvert --to notebook --execute --ExecutePreprocessor.timeout=600
            --output-dir ${CMAKE_CURRENT_BINARY_DIR}/notebooks ${PROJECT_SOURCE_DIR}/examples/notebooks/${notebook}.ipynb)
  set_tests_properties(python.notebook.${notebook} PROPERTIES LABELS "python;long" TIMEOUT 900
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;MODMD_NOTEBOOK_OUT=${CMAKE_CURRENT_BINARY_DIR}/notebooks;PYTHONDONTWRITEBYTECODE=1")
endforeach()
