# Tests of embody-server. Unit tests (no network: net/ runs the sessions on Beast's in-memory
# test stream) and end-to-end tests that start the real binary on 127.0.0.1 with an ephemeral
# port (pytest, tests/server/e2e).
add_executable(embody_server_tests pose_guard_test.cpp hub_test.cpp config_test.cpp proportions_test.cpp
               recording_test.cpp demo_bots_test.cpp net/avatar_session_test.cpp net/room_fanout_test.cpp
               net/static_files_test.cpp)
target_link_libraries(embody_server_tests PRIVATE embody_sim embody_net embody_motion_db
                      embody_test_support)
target_compile_definitions(embody_server_tests PRIVATE
  EMBODY_MOCAP_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../data/mocap")
gtest_discover_tests(embody_server_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "server.")

set(EMBODY_VENV_PYTHON ${PROJECT_SOURCE_DIR}/.venv/bin/python)
if(EXISTS ${EMBODY_VENV_PYTHON} AND TARGET embody-server)
  add_test(NAME server.e2e
           COMMAND ${EMBODY_VENV_PYTHON} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/e2e --server $<TARGET_FILE:embody-server>)
  set_tests_properties(server.e2e PROPERTIES TIMEOUT 300)
  # The short fault runs (tests/server/faults/README.md): a reconnect storm, accept pressure.
  add_test(NAME server.faults
           COMMAND ${EMBODY_VENV_PYTHON} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/faults --server $<TARGET_FILE:embody-server>)
  set_tests_properties(server.faults PROPERTIES TIMEOUT 300)
endif()
