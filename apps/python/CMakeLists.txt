# The Python module `modmd` (pybind11): scenes run and inspected from Python (docs/python.md).
# Built for Debian's python3, whose numpy, h5py and pytest the tests use; into build/python
# (PYTHONPATH=build/python), installed into the Debian dist-packages directory under the prefix.
set(MODMD_PYTHON /usr/bin/python3 CACHE FILEPATH "the Python the modmd module is built for")
set(MODMD_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "where `cmake --install` puts the modmd Python module (relative to the prefix)")
set(Python_EXECUTABLE ${MODMD_PYTHON})
find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 REQUIRED CONFIG)

pybind11_add_module(modmd_python NO_EXTRAS module.cpp)  # no LTO: the core is not built with it
file(RELATIVE_PATH module_to_libdir /${MODMD_PYTHON_INSTALL_DIR} /${CMAKE_INSTALL_LIBDIR})
set_target_properties(modmd_python PROPERTIES OUTPUT_NAME modmd
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python
  INSTALL_RPATH "$ORIGIN/${module_to_libdir}")
target_link_libraries(modmd_python PRIVATE modmd_core modmd_warnings fmt::fmt)
install(TARGETS modmd_python LIBRARY DESTINATION ${MODMD_PYTHON_INSTALL_DIR})
