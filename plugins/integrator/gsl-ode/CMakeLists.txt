find_package(GSL REQUIRED)
modmd_add_plugin(NAME gsl-ode SOURCES gsl_ode.cpp LIBRARIES GSL::gsl)
