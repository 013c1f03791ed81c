# Tests of embody-hid-bridge. Sources live under tests/clients/hid_bridge/ (mirroring the tree);
# the targets are declared here because tests/clients/CMakeLists.txt belongs to the C++ clients.
set(HID_BRIDGE_TEST_DIR "${PROJECT_SOURCE_DIR}/tests/clients/hid_bridge")

add_executable(embody_hid_bridge_tests
  ${HID_BRIDGE_TEST_DIR}/profile_test.cpp
  ${HID_BRIDGE_TEST_DIR}/report_decoder_test.cpp
  ${HID_BRIDGE_TEST_DIR}/recorded_device_test.cpp
  ${HID_BRIDGE_TEST_DIR}/calibration_test.cpp
  ${HID_BRIDGE_TEST_DIR}/bridge_test.cpp
  ${HID_BRIDGE_TEST_DIR}/device_list_test.cpp)
target_link_libraries(embody_hid_bridge_tests PRIVATE embody_hid_bridge_io embody_test_support
                                                      embody_options)
target_compile_definitions(embody_hid_bridge_tests PRIVATE
  EMBODY_HID_PROFILES_DIR="${EMBODY_HID_PROFILES_DIR}"
  EMBODY_HID_TEST_DATA_DIR="${HID_BRIDGE_TEST_DIR}/data")
gtest_discover_tests(embody_hid_bridge_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "clients.hid_bridge.")

# End to end against the real server (when it is built): the bridge binary, recorded reports in,
# frames out, decoded by an observer client.
if(TARGET embody-server AND TARGET embody_client)
  add_executable(embody_hid_bridge_e2e_tests ${HID_BRIDGE_TEST_DIR}/e2e_test.cpp)
  target_link_libraries(embody_hid_bridge_e2e_tests PRIVATE embody_hid_bridge_lib embody_client embody_test_support
                                                            embody_options)
  target_include_directories(embody_hid_bridge_e2e_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/clients)
  target_compile_definitions(embody_hid_bridge_e2e_tests PRIVATE
    EMBODY_HID_PROFILES_DIR="${EMBODY_HID_PROFILES_DIR}"
    EMBODY_HID_TEST_DATA_DIR="${HID_BRIDGE_TEST_DIR}/data"
    EMBODY_SERVER_BINARY="$<TARGET_FILE:embody-server>"
    EMBODY_HID_BRIDGE_BINARY="$<TARGET_FILE:embody-hid-bridge>")
  add_dependencies(embody_hid_bridge_e2e_tests embody-server embody-hid-bridge)
  gtest_discover_tests(embody_hid_bridge_e2e_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "clients.hid_bridge."
                       PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)
endif()
