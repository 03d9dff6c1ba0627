modmd_add_plugin(NAME kepler SOURCES kepler.cpp)
# kepler-orbit: the initializer that puts test particles on a Kepler ellipse (for the examples).
modmd_add_plugin(NAME kepler-orbit SOURCES kepler_orbit.cpp)
