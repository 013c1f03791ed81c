# embody-hid-bridge: tracked devices read with hidapi, streamed to a room as one user (README.md).
# Depends on proto, the C++ client library, hidapi, nlohmann-json and GLM; never on core/ or server/.

# Everything but main() and the hidapi/client glue, so tests run the whole bridge without hardware.
add_library(embody_hid_bridge_lib STATIC
  src/profile.cpp
  src/report_decoder.cpp
  src/hid_device.cpp
  src/recorded_device.cpp
  src/calibration.cpp
  src/bridge.cpp)
target_include_directories(embody_hid_bridge_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(embody_hid_bridge_lib
  PUBLIC embody_proto glm::glm nlohmann_json::nlohmann_json
  PRIVATE embody_options)
target_compile_features(embody_hid_bridge_lib PUBLIC cxx_std_20)

# hidapi and the server connection.
add_library(embody_hid_bridge_io STATIC
  src/hidapi_device.cpp
  src/device_list.cpp)
target_link_libraries(embody_hid_bridge_io
  PUBLIC embody_hid_bridge_lib PkgConfig::HIDAPI
  PRIVATE embody_options)

set(EMBODY_HID_PROFILES_DIR "${CMAKE_CURRENT_SOURCE_DIR}/profiles")
add_executable(embody-hid-bridge src/main.cpp src/client_sink.cpp)
target_link_libraries(embody-hid-bridge PRIVATE embody_hid_bridge_io embody_client embody_options)
target_compile_definitions(embody-hid-bridge PRIVATE
  EMBODY_HID_PROFILES_DIR="${EMBODY_HID_PROFILES_DIR}")

if(EMBODY_BUILD_TESTS)
  include(tests/CMakeLists.txt)
endif()
