# model/: physics only (ERLS beams and mechanisms, integration, linearization).
file(GLOB FLEXLAB_MODEL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(flexlab_model STATIC ${FLEXLAB_MODEL_SOURCES} ${FLEXLAB_SOURCE_DIR}/cmake/empty.cpp)
target_include_directories(flexlab_model PUBLIC ${FLEXLAB_SOURCE_DIR})
target_link_libraries(flexlab_model PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
  SUNDIALS::sunlinsoldense_shared)
# The source tree's config/ and web/: model/data_dirs.cpp's last resort (a build tree's binaries).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/data_dirs.cpp PROPERTIES
  COMPILE_DEFINITIONS "FLEXLAB_SOURCE_TREE=\"${FLEXLAB_SOURCE_DIR}\"")
