add_executable(modmd modmd/main.cpp modmd/commands.cpp)
target_link_libraries(modmd PRIVATE modmd_core modmd_warnings fmt::fmt CLI11::CLI11)
install(TARGETS modmd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
