# server/: the `flexlab` executable: CLI, HTTP server (Boost.Beast), REST API.
file(GLOB FLEXLAB_SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER FLEXLAB_SERVER_SOURCES EXCLUDE REGEX ".*/main\\.cpp$")
add_library(flexlab_app STATIC ${FLEXLAB_SERVER_SOURCES})
target_include_directories(flexlab_app PUBLIC ${FLEXLAB_SOURCE_DIR})
target_link_libraries(flexlab_app PUBLIC flexlab_experiment Boost::headers Threads::Threads)
target_compile_definitions(flexlab_app PUBLIC FLEXLAB_VERSION="${PROJECT_VERSION}")
add_executable(flexlab main.cpp)
target_link_libraries(flexlab PRIVATE flexlab_app)
