# hardware/experiment/: a run assembled from a config — controller design (LQR, MPC, PID,
# hybrid, robust), plant families, experiments and their reports, live retuning, hardware
# runs; cable/ the cable robot's. Built on the runtime (flexlab_hardware).
file(GLOB FLEXLAB_EXPERIMENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/cable/*.cpp)
add_library(flexlab_experiment STATIC ${FLEXLAB_EXPERIMENT_SOURCES})
target_link_libraries(flexlab_experiment PUBLIC flexlab_hardware)
