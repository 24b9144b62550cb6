# hardware/: the rig-and-loop runtime — Rig, SimRig, NetworkRig and the rig protocol, the
# clocks, Loop, Recorder, LiveInputs, Scenario (the Controller contract is control/controller.h).
# It never includes what lies beneath it: experiment/ assembles runs from configs (JSON →
# controller design → Loop), emulator/ is flexlab-rig's side of the wire.
file(GLOB FLEXLAB_HARDWARE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(flexlab_hardware STATIC ${FLEXLAB_HARDWARE_SOURCES})
target_include_directories(flexlab_hardware PUBLIC ${FLEXLAB_SOURCE_DIR})
target_link_libraries(flexlab_hardware PUBLIC flexlab_control flexlab_model PkgConfig::SODIUM)
add_subdirectory(experiment)
add_subdirectory(emulator)
