# tests/clients/: the Python client (clients/python), the Octave/MATLAB example
# (clients/octave) and the served OpenAPI document, each against a real `flexlab serve`
# the test starts on a free loopback port (tests/clients/flexlab_server.py). They pace
# live sessions to the wall clock: they run alone.
#
# Debian's python3 first: the validator of test_openapi_schema.py comes from Debian's
# packages (python3-jsonschema, openapi-specification), which install for /usr/bin/python3
# and not for another python3 earlier on the PATH.
find_program(FLEXLAB_TEST_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT FLEXLAB_TEST_PYTHON3)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  set(FLEXLAB_TEST_PYTHON3 ${Python3_EXECUTABLE})
endif()

set(client_test_env
  "FLEXLAB_BIN=$<TARGET_FILE:flexlab>"
  "FLEXLAB_WEB=${FLEXLAB_SOURCE_DIR}/web"
  "FLEXLAB_CONFIG=${FLEXLAB_SOURCE_DIR}/config"
  "PYTHONDONTWRITEBYTECODE=1")

add_test(NAME clients_python
  COMMAND ${FLEXLAB_TEST_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_python_client.py -v)
add_test(NAME clients_openapi_schema
  COMMAND ${FLEXLAB_TEST_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_openapi_schema.py -v)
add_test(NAME clients_octave_example
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_octave_example.sh)

set_tests_properties(clients_python clients_openapi_schema clients_octave_example PROPERTIES
  ENVIRONMENT "${client_test_env}" TIMEOUT 120 RUN_SERIAL TRUE)
# Without octave the example's test exits 77: skipped, not passed.
set_tests_properties(clients_octave_example PROPERTIES SKIP_RETURN_CODE 77)
