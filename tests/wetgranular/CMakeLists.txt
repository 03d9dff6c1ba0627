# Contact forces with pair history beside the neighbour list: hertz and willett-bridge in one
# test (one ctest entry), with the pair history they share carried through list rebuilds,
# re-sorts and periodic wraps.
add_executable(test_contact_forces test_contact_forces.cpp)
target_link_libraries(test_contact_forces PRIVATE modmd_test_main)
add_test(NAME wetgranular.contact-forces COMMAND test_contact_forces)
set_tests_properties(wetgranular.contact-forces PROPERTIES TIMEOUT 300)
