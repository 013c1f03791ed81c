# Tests for proto/: codec behaviour plus the shared golden vectors in proto/vectors/.
add_executable(embody_proto_tests
  binary_test.cpp
  text_test.cpp
  token_test.cpp
  vectors_test.cpp)
target_link_libraries(embody_proto_tests PRIVATE embody_proto embody_test_support nlohmann_json::nlohmann_json)
get_filename_component(EMBODY_PROTO_VECTORS_DIR "${CMAKE_CURRENT_LIST_DIR}/../../proto/vectors" ABSOLUTE)
target_compile_definitions(embody_proto_tests PRIVATE EMBODY_PROTO_VECTORS_DIR="${EMBODY_PROTO_VECTORS_DIR}")
gtest_discover_tests(embody_proto_tests DISCOVERY_TIMEOUT 60)

# The committed vectors are exactly what the generator writes today (provenance check): any
# codec change that alters bytes must come with regenerated vectors.
add_test(NAME proto.vectors_match_generator
         COMMAND sh -c "rm -rf '${CMAKE_CURRENT_BINARY_DIR}/vectors' && '$<TARGET_FILE:embody-proto-vectors>' '${CMAKE_CURRENT_BINARY_DIR}/vectors' >/dev/null && diff -r -x README.md '${CMAKE_CURRENT_BINARY_DIR}/vectors' '${EMBODY_PROTO_VECTORS_DIR}'")
