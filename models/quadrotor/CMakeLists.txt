# The simulated quadrotor plant (not the MPC's model).
kestrel_library(kestrel_quadrotor SOURCES quadrotor.cpp DEPS kestrel_base Eigen3::Eigen)
kestrel_embed_text(kestrel_quadrotor ${KESTREL_ROOT}/models/params/quadrotor.yaml kestrel_quadrotor_yaml)
