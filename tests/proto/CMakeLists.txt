# Tests for proto/: codec behaviour plus the shared golden vectors in proto/vectors/.
add_executable(embody_proto_tests
  binary_test.cpp
  text_test.cpp
  token_test.cpp
  vectors_test.cpp
  protocol_doc_test.cpp)
target_link_libraries(embody_proto_tests PRIVATE embody_proto embody_test_support nlohmann_json::nlohmann_json)
get_filename_component(EMBODY_PROTO_VECTORS_DIR "${CMAKE_CURRENT_LIST_DIR}/../../proto/vectors" ABSOLUTE)
target_compile_definitions(embody_proto_tests PRIVATE EMBODY_PROTO_VECTORS_DIR="${EMBODY_PROTO_VECTORS_DIR}"
  EMBODY_PROTOCOL_MD="${PROJECT_SOURCE_DIR}/docs/protocol.md")
gtest_discover_tests(embody_proto_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "proto.")

# The committed vectors are exactly what the generator writes today (provenance check): any
# codec change that alters bytes must come with regenerated vectors.
add_test(NAME proto.vectors_match_generator
         COMMAND sh -c "rm -rf '${CMAKE_CURRENT_BINARY_DIR}/vectors' && '$<TARGET_FILE:embody-proto-vectors>' '${CMAKE_CURRENT_BINARY_DIR}/vectors' >/dev/null && diff -r -x README.md '${CMAKE_CURRENT_BINARY_DIR}/vectors' '${EMBODY_PROTO_VECTORS_DIR}'")

# wire.h (and the TypeScript and Python wire modules) are what proto/tools/gen_wire.py makes from
# proto/spec/*.json: an edit to a spec without regenerating fails here (and in vitest and pytest).
add_test(NAME proto.wire_matches_spec
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/proto/tools/gen_wire.py --check)

# The viewer's segment masses (proto/spec/segment_masses.json) are the solver's table. The only
# proto test that links core: it checks a copy, so the protocol library itself never sees core.
add_executable(embody_proto_spec_tests segment_masses_test.cpp)
target_link_libraries(embody_proto_spec_tests PRIVATE embody_core embody_test_support nlohmann_json::nlohmann_json)
target_compile_definitions(embody_proto_spec_tests PRIVATE
  EMBODY_SEGMENT_MASSES_JSON="${PROJECT_SOURCE_DIR}/proto/spec/segment_masses.json")
gtest_discover_tests(embody_proto_spec_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "proto.")
