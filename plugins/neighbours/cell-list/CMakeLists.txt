find_package(CGAL REQUIRED)
# The cell tiling and its stencil derivation (CGAL), a library of their own so that the tiling
# test (tests/) links the code the plugin runs.
add_library(modmd_cell_tiling STATIC tiling.cpp cell_distance.cpp)
set_target_properties(modmd_cell_tiling PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(modmd_cell_tiling PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(modmd_cell_tiling PUBLIC modmd_core CGAL::CGAL PRIVATE modmd_warnings)
modmd_add_plugin(NAME cell-list SOURCES cell_list.cpp LIBRARIES modmd_cell_tiling)
