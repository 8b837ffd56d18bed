# CVODE (SUNDIALS 6.4) reference integrator and the RK4-vs-CVODE model check.
kestrel_library(kestrel_cvode_reference SOURCES cvode_reference.cpp
  DEPS kestrel_point_mass SUNDIALS::cvode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense)
