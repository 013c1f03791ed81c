# Test suites mirror the source tree: tests/core for core/, tests/proto for proto/, and so on.
# Each folder owns a CMakeLists.txt; shared matchers live in tests/support.
add_library(embody_test_support INTERFACE)
target_include_directories(embody_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(embody_test_support INTERFACE GTest::gtest GTest::gtest_main glm::glm embody_options)

# The architecture stays true: forbidden include edges fail this test (docs/architecture.md).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME architecture.include_edges
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py ${PROJECT_SOURCE_DIR})
add_test(NAME architecture.layer_checker_catches_forbidden_edge
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py --self-test)

# The viewer's default avatar is generated: the committed .vrm files are what the generator builds,
# and they parse as the 22-joint VRM rig (clients/web/tools/make_mannequin.py).
add_test(NAME clients.web_default_avatar_matches_generator
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/clients/web/tools/make_mannequin.py --check)

foreach(part core proto server tools clients bench)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt")
    add_subdirectory(${part})
  endif()
endforeach()
