# Tests for core/motion_db (embody_motion_db): the match gait's database built from captures, on
# small clips written in the tests (core/mocap's tiny_bvh.h).
add_executable(embody_motion_db_tests capture_database_test.cpp)
target_link_libraries(embody_motion_db_tests PRIVATE embody_motion_db embody_test_support
                      embody_options)
target_include_directories(embody_motion_db_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../mocap)
gtest_discover_tests(embody_motion_db_tests DISCOVERY_TIMEOUT 60)
