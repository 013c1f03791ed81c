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

# Regenerates proto/vectors/ (see proto/vectors/README.md).
add_executable(embody-proto-vectors tools/make_vectors.cpp)
target_link_libraries(embody-proto-vectors PRIVATE embody_proto embody_options)

if(EMBODY_FUZZ)
  add_subdirectory(fuzz)
endif()
