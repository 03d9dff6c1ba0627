find_package(CGAL REQUIRED)
modmd_add_plugin(NAME cell-list SOURCES cell_list.cpp tiling.cpp cell_distance.cpp LIBRARIES CGAL::CGAL)
