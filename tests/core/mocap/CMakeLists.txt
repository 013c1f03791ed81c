# Tests for core/mocap (embody_mocap): the BVH reader and the ground truth and device tracks derived
# from it, on small clips written in the tests (tiny_bvh.h) and on the bundled CMU clips.
add_executable(embody_mocap_tests bvh_test.cpp capture_test.cpp)
target_link_libraries(embody_mocap_tests PRIVATE embody_mocap embody_test_support embody_options)
target_include_directories(embody_mocap_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(embody_mocap_tests PRIVATE
  EMBODY_MOCAP_DIR="${PROJECT_SOURCE_DIR}/data/mocap")
gtest_discover_tests(embody_mocap_tests DISCOVERY_TIMEOUT 60)
