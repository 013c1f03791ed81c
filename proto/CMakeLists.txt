# embody_proto: the wire protocol. Depends on the standard library and nlohmann-json only
# (docs/architecture.md); never on core/, GLM or Boost.
add_library(embody_proto
  src/errors.cpp
  src/binary.cpp
  src/text.cpp
  src/token.cpp)
add_library(embody::proto ALIAS embody_proto)
target_include_directories(embody_proto PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(embody_proto PUBLIC nlohmann_json::nlohmann_json PRIVATE embody_options)
target_compile_features(embody_proto PUBLIC cxx_std_20)

# wire.h is generated from spec/wire.json by tools/gen_wire.py (with the TypeScript and Python
# wire modules; README.md). The build checks that the committed files are what the specs make, so
# a spec edited without regenerating fails here first; `cmake --build <dir> --target
# embody-proto-wire` regenerates them.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  set(EMBODY_WIRE_INPUTS ${CMAKE_CURRENT_SOURCE_DIR}/spec/wire.json
      ${CMAKE_CURRENT_SOURCE_DIR}/spec/segment_masses.json ${CMAKE_CURRENT_SOURCE_DIR}/tools/gen_wire.py
      ${CMAKE_CURRENT_SOURCE_DIR}/include/embody/proto/wire.h
      ${PROJECT_SOURCE_DIR}/clients/web/src/proto/wire.ts
      ${PROJECT_SOURCE_DIR}/clients/web/src/body/segment_masses.ts
      ${PROJECT_SOURCE_DIR}/clients/python/embody_client/wire.py)
  add_custom_command(
    OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/wire_matches_spec.stamp
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tools/gen_wire.py --check
    COMMAND ${CMAKE_COMMAND} -E touch ${CMAKE_CURRENT_BINARY_DIR}/wire_matches_spec.stamp
    DEPENDS ${EMBODY_WIRE_INPUTS}
    COMMENT "Checking wire.h, wire.ts, wire.py against proto/spec"
    VERBATIM)
  add_custom_target(embody-proto-wire-check DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/wire_matches_spec.stamp)
  add_dependencies(embody_proto embody-proto-wire-check)
  add_custom_target(embody-proto-wire
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tools/gen_wire.py
    COMMENT "Regenerating wire.h, wire.ts, wire.py and segment_masses.ts from proto/spec"
    VERBATIM)
endif()

# Regenerates proto/vectors/ (see proto/vectors/README.md).
add_executable(embody-proto-vectors tools/make_vectors.cpp)
target_link_libraries(embody-proto-vectors PRIVATE embody_proto embody_options)

if(EMBODY_FUZZ)
  add_subdirectory(fuzz)
endif()
