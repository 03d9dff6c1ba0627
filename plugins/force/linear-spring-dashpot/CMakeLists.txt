modmd_add_plugin(NAME linear-spring-dashpot SOURCES linear_spring_dashpot.cpp)
