# hardware/emulator/: flexlab-rig, a simulated rig on the far side of the rig protocol
# (RigSession over UDP, its plant made from an experiment config).
add_library(flexlab_emulator STATIC rig_emulator.cpp)
target_link_libraries(flexlab_emulator PUBLIC flexlab_experiment)
add_executable(flexlab-rig flexlab_rig_main.cpp)
target_link_libraries(flexlab-rig PRIVATE flexlab_emulator)
