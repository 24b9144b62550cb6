# hardware/: rigs and the control loop (Rig, SimRig, NetworkRig, Scenario, Loop, Recorder; the Controller contract is control/controller.h) and the assembly of runs from configs.
file(GLOB FLEXLAB_HARDWARE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(flexlab_hardware STATIC ${FLEXLAB_HARDWARE_SOURCES} ${FLEXLAB_SOURCE_DIR}/cmake/empty.cpp)
target_include_directories(flexlab_hardware PUBLIC ${FLEXLAB_SOURCE_DIR})
target_link_libraries(flexlab_hardware PUBLIC flexlab_control flexlab_model PkgConfig::SODIUM)
add_executable(flexlab-rig emulator/flexlab_rig_main.cpp)
target_link_libraries(flexlab-rig PRIVATE flexlab_hardware)
