# The exact union-of-balls geometry, shared by the plugin and `modmd minkowski` (apps/).
find_package(CGAL REQUIRED)
add_library(modmd_minkowski_geometry STATIC union_geometry.cpp)
target_include_directories(modmd_minkowski_geometry PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(modmd_minkowski_geometry PRIVATE CGAL::CGAL modmd_warnings)
target_compile_features(modmd_minkowski_geometry PUBLIC cxx_std_20)
modmd_add_plugin(NAME minkowski SOURCES minkowski.cpp LIBRARIES modmd_minkowski_geometry)
