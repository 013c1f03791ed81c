# Tests for core/: one file per source, test names read as behaviour.
add_executable(embody_core_tests
  balance_test.cpp
  body_profile_test.cpp
  body_solver_test.cpp
  gait_test.cpp
  limbs_test.cpp
  match_features_test.cpp
  match_gait_test.cpp
  motion_database_test.cpp
  no_allocation_test.cpp
  skeleton_test.cpp
  solver_params_test.cpp
  tracking_filter_test.cpp
  tracking_input_test.cpp
  trunk_test.cpp
  two_bone_ik_test.cpp)
target_link_libraries(embody_core_tests PRIVATE embody_core embody_test_support embody_options)
gtest_discover_tests(embody_core_tests DISCOVERY_TIMEOUT 60)

# core/mocap's tests: their own executable, as embody_mocap is its own library.
add_subdirectory(mocap)
# core/motion_db's tests likewise.
add_subdirectory(motion_db)
