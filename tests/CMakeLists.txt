# tests/: one GoogleTest executable per layer, each test file one concept; benchmarks in bench/.
# Each file's helpers live in a namespace named after the file (not an anonymous one), so
# that a unity build (FLEXLAB_UNITY_TESTS) can compile several files as one.
include(GoogleTest)
function(flexlab_unity_test target)
  if(FLEXLAB_UNITY_TESTS)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${FLEXLAB_UNITY_BATCH})
  endif()
endfunction()
set(lib_model flexlab_model)
set(lib_control flexlab_control)
set(lib_hardware flexlab_hardware)   # the runtime alone: it links without the design stack
set(lib_experiment flexlab_experiment)
set(lib_emulator flexlab_emulator)
set(lib_server flexlab_app flexlab_emulator)  # the hardware-session tests run flexlab-rig's emulator
foreach(layer model control hardware experiment emulator server)
  file(GLOB layer_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/robust/*.cpp)
  if(layer_tests)
    add_executable(test_${layer} ${layer_tests})
    target_link_libraries(test_${layer} PRIVATE ${lib_${layer}} GTest::gtest_main)
    flexlab_unity_test(test_${layer})
    target_compile_definitions(test_${layer} PRIVATE FLEXLAB_CONFIG_DIR="${FLEXLAB_SOURCE_DIR}/config"
      FLEXLAB_WEB_DIR="${FLEXLAB_SOURCE_DIR}/web" FLEXLAB_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
    target_include_directories(test_${layer} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    # The server's tests pace live sessions to the wall clock: they run alone.
    set(serial FALSE)
    if(layer STREQUAL "server")
      set(serial TRUE)
    endif()
    gtest_discover_tests(test_${layer} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 RUN_SERIAL ${serial})
  endif()
endforeach()
# A suite that paces to the wall clock (or counts the process's mallocs): test_<dir> from
# tests/<dir>/*.cpp, linked to `lib`; it runs alone (RUN_SERIAL), 300 s at most.
function(add_serial_suite dir lib)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(sources)
    add_executable(test_${dir} ${sources})
    target_link_libraries(test_${dir} PRIVATE ${lib} GTest::gtest_main)
    flexlab_unity_test(test_${dir})
    target_compile_definitions(test_${dir} PRIVATE FLEXLAB_CONFIG_DIR="${FLEXLAB_SOURCE_DIR}/config"
      FLEXLAB_WEB_DIR="${FLEXLAB_SOURCE_DIR}/web")
    gtest_discover_tests(test_${dir} DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE TIMEOUT 300)
  endif()
endfunction()
# The live server's load test: timing-sensitive.
add_serial_suite(load flexlab_app)
# The hardware loop end to end (NetworkRig ↔ flexlab-rig's emulator over loopback, in
# real time, with faults): paced to the wall clock.
add_serial_suite(rig flexlab_emulator)
# Hardening (docs/security.md): each attack on a real `flexlab serve` process, which
# must refuse it clearly and go on serving; timing-sensitive, so alone.
add_serial_suite(security "flexlab_app;flexlab_emulator")
target_compile_definitions(test_security PRIVATE FLEXLAB_BIN="$<TARGET_FILE:flexlab>")
add_dependencies(test_security flexlab)
# Allocation on the control path: the Loop with each controller on a SimRig, and over a
# NetworkRig against the emulator in real time. Its one source includes
# tests/malloc_counter.h (it defines malloc).
add_serial_suite(alloc flexlab_emulator)

if(FLEXLAB_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  if(bench_sources)
    add_executable(flexlab_bench ${bench_sources})
    target_link_libraries(flexlab_bench PRIVATE flexlab_app benchmark::benchmark)
    target_compile_definitions(flexlab_bench PRIVATE FLEXLAB_CONFIG_DIR="${FLEXLAB_SOURCE_DIR}/config")
  endif()
  # Sessions per core (docs/performance.md, "Server"): its own main, pins itself to one CPU.
  add_executable(flexlab_sessions_per_core ${CMAKE_CURRENT_SOURCE_DIR}/bench/sessions_per_core/sessions_per_core.cpp)
  target_link_libraries(flexlab_sessions_per_core PRIVATE flexlab_app)
  target_compile_definitions(flexlab_sessions_per_core PRIVATE FLEXLAB_CONFIG_DIR="${FLEXLAB_SOURCE_DIR}/config")
  # The nonlinear plant's integrators side by side on every shipped experiment (docs/performance.md).
  add_executable(flexlab_integrators ${CMAKE_CURRENT_SOURCE_DIR}/bench/integrators/integrators.cpp)
  target_link_libraries(flexlab_integrators PRIVATE flexlab_experiment)
  target_compile_definitions(flexlab_integrators PRIVATE FLEXLAB_CONFIG_DIR="${FLEXLAB_SOURCE_DIR}/config")
  # The QP solver on problems in the benchmark text format (tests/data/qp/README.md).
  add_executable(flexlab_qp_problems ${CMAKE_CURRENT_SOURCE_DIR}/bench/qp_problems/qp_problems.cpp)
  target_link_libraries(flexlab_qp_problems PRIVATE flexlab_control)
  target_include_directories(flexlab_qp_problems PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # Real-time jitter of RealTimeClock (10 s at 1 kHz, empty body): its own main.
  add_executable(flexlab_rt_jitter ${CMAKE_CURRENT_SOURCE_DIR}/bench/rt_jitter/rt_jitter.cpp)
  target_link_libraries(flexlab_rt_jitter PRIVATE flexlab_hardware)
endif()

# What reaches the program from outside, under libFuzzer for 60 s each (scripts/fuzz
# builds the targets with clang, ASan and UBSan; the two that reach most of the program
# link this build's libraries; scripts/setup installs clang and libFuzzer).
foreach(target session_command rig_protocol http_request experiment_body)
  add_test(NAME fuzz_${target} COMMAND ${FLEXLAB_SOURCE_DIR}/scripts/fuzz ${target})
  set_tests_properties(fuzz_${target} PROPERTIES TIMEOUT 900
    ENVIRONMENT "FUZZ_SECONDS=60;FUZZ_OUT=${CMAKE_BINARY_DIR}/fuzz/${target};FUZZ_BUILD=${CMAKE_BINARY_DIR}")
endforeach()

# The dashboard in headless Chromium against a real `flexlab serve` (Playwright;
# scripts/setup installs chromium and web/'s npm packages). Paced: runs alone.
add_test(NAME dashboard_browser COMMAND node ${FLEXLAB_SOURCE_DIR}/tests/web/dashboard.test.mjs
  $<TARGET_FILE:flexlab> ${FLEXLAB_SOURCE_DIR}/web ${CMAKE_BINARY_DIR}/web-test $<TARGET_FILE:flexlab-rig>)
set_tests_properties(dashboard_browser PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# `flexlab plot` on every shipped experiment: each chart's curves are the run's CSV (tests/plot).
add_test(NAME flexlab_plot_svgs COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/plot/test_plot.py $<TARGET_FILE:flexlab>
  ${FLEXLAB_SOURCE_DIR}/config ${CMAKE_BINARY_DIR}/plot-test)
set_tests_properties(flexlab_plot_svgs PROPERTIES TIMEOUT 600 ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)

# Thesis ch. 3: the LQR step's vibration suppressed after about 0.05 s (scripts/oscillatory_part).
add_test(NAME thesis_lqr_vibration COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/experiment/test_lqr_vibration.py
  $<TARGET_FILE:flexlab> ${FLEXLAB_SOURCE_DIR}/config ${CMAKE_BINARY_DIR}/thesis-test)
set_tests_properties(thesis_lqr_vibration PROPERTIES TIMEOUT 120 ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)

# Sweeps on a single-node Slurm started for the test (tests/slurm; runs as root).
add_test(NAME slurm_sweep COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/slurm/test_slurm_sweep.py
  $<TARGET_FILE:flexlab> ${FLEXLAB_SOURCE_DIR}/config ${CMAKE_BINARY_DIR}/slurm-test)
set_tests_properties(slurm_sweep PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)

# Two `flexlab serve --instance` behind HAProxy with deploy/haproxy.cfg (tests/proxy).
add_test(NAME haproxy_instances COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/proxy/test_haproxy.py
  $<TARGET_FILE:flexlab> ${FLEXLAB_SOURCE_DIR}/config ${FLEXLAB_SOURCE_DIR}/web ${FLEXLAB_SOURCE_DIR}/deploy/haproxy.cfg
  ${CMAKE_BINARY_DIR}/haproxy-test)
set_tests_properties(haproxy_instances PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)

# The layers' include rules and no include cycle (scripts/check_layout, docs/architecture.md);
# that the runtime links without the design stack, test_hardware shows (it links flexlab_hardware only).
add_test(NAME layout_includes COMMAND python3 ${FLEXLAB_SOURCE_DIR}/scripts/check_layout)

# The Python client and the Octave example against a live `flexlab serve`, and the served
# OpenAPI document against the OpenAPI 3.0 schema (clients/, docs/clients.md).
add_subdirectory(clients)

# cmake --install into a temporary prefix, the installed flexlab run and served from
# there (it finds its data beside itself), and the .deb CPack makes of the same.
add_test(NAME install_prefix COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.py ${CMAKE_BINARY_DIR})
set_tests_properties(install_prefix PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)

# The installed command itself, as a person runs it.
add_test(NAME flexlab_cli_help COMMAND flexlab help)
add_test(NAME flexlab_cli_bad_args COMMAND flexlab linearize --mechanism lshape)
set_tests_properties(flexlab_cli_bad_args PROPERTIES WILL_FAIL TRUE)
add_test(NAME flexlab_cli_modes COMMAND flexlab modes --mechanism lshape --q 90 --count 3)
add_test(NAME flexlab_cli_sweep COMMAND flexlab sweep fig4_7_length_grid --out ${CMAKE_BINARY_DIR}/sweep-cli --jobs 2 --resume)
add_test(NAME flexlab_cli_family COMMAND flexlab family --mechanism lshape --q 90 --points 20 --format csv)
add_test(NAME flexlab_cli_hankel COMMAND flexlab hankel --mechanism lshape --q 90 --order 24 --points 20)
add_test(NAME flexlab_cli_robust COMMAND flexlab robust fig5_14_robust_step --variant ls_nominal --points 20)
