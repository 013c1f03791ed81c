# Tests of the C++ clients: the client library, the mocap pose source of embody-replay and
# embody-loadgen, and (when embody-server is built) both end to end against the real server on
# 127.0.0.1 with an ephemeral port.
if(NOT TARGET embody_client)
  return()
endif()

# The HID bridge's tests (issue 9) live in their own folder, owned by the bridge.
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/hid_bridge/CMakeLists.txt")
  add_subdirectory(hid_bridge)
endif()

set(EMBODY_MOCAP_DIR_DEF EMBODY_MOCAP_DIR="${PROJECT_SOURCE_DIR}/data/mocap")

add_executable(embody_client_tests url_test.cpp backoff_test.cpp cli_test.cpp
               connection_target_test.cpp)
target_link_libraries(embody_client_tests PRIVATE embody_client embody_test_support)
gtest_discover_tests(embody_client_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "clients.")

if(TARGET embody_replay_lib)
  add_executable(embody_replay_tests mocap_track_test.cpp)
  target_link_libraries(embody_replay_tests PRIVATE embody_replay_lib embody_test_support)
  target_compile_definitions(embody_replay_tests PRIVATE ${EMBODY_MOCAP_DIR_DEF})
  gtest_discover_tests(embody_replay_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "clients.")
endif()

if(TARGET embody_loadgen_lib)
  add_executable(embody_loadgen_tests loadgen_stats_test.cpp)
  target_link_libraries(embody_loadgen_tests PRIVATE embody_loadgen_lib embody_test_support)
  gtest_discover_tests(embody_loadgen_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "clients.")
endif()

if(TARGET embody-server)
  add_executable(embody_client_server_tests client_server_test.cpp)
  target_link_libraries(embody_client_server_tests PRIVATE embody_client embody_test_support)
  target_compile_definitions(embody_client_server_tests PRIVATE
    EMBODY_SERVER_BINARY="$<TARGET_FILE:embody-server>")
  add_dependencies(embody_client_server_tests embody-server)
  gtest_discover_tests(embody_client_server_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "clients."
                       PROPERTIES TIMEOUT 60 RUN_SERIAL TRUE)
  if(TARGET embody-replay)
    add_executable(embody_replay_cli_tests replay_cli_test.cpp)
    target_link_libraries(embody_replay_cli_tests PRIVATE embody_test_support)
    target_compile_definitions(embody_replay_cli_tests PRIVATE ${EMBODY_MOCAP_DIR_DEF}
      EMBODY_SERVER_BINARY="$<TARGET_FILE:embody-server>"
      EMBODY_REPLAY_BINARY="$<TARGET_FILE:embody-replay>")
    add_dependencies(embody_replay_cli_tests embody-server embody-replay)
    gtest_discover_tests(embody_replay_cli_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "clients."
                         PROPERTIES TIMEOUT 60 RUN_SERIAL TRUE)
  endif()
  if(TARGET embody-loadgen)
    add_executable(embody_loadgen_cli_tests loadgen_cli_test.cpp)
    target_link_libraries(embody_loadgen_cli_tests PRIVATE embody_test_support
                          nlohmann_json::nlohmann_json)
    target_compile_definitions(embody_loadgen_cli_tests PRIVATE
      EMBODY_SERVER_BINARY="$<TARGET_FILE:embody-server>"
      EMBODY_LOADGEN_BINARY="$<TARGET_FILE:embody-loadgen>")
    add_dependencies(embody_loadgen_cli_tests embody-server embody-loadgen)
    gtest_discover_tests(embody_loadgen_cli_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "clients."
                         PROPERTIES TIMEOUT 60 RUN_SERIAL TRUE)
  endif()
endif()
