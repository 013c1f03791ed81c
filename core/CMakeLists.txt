# embody_core: the body solver. Depends on GLM and the C++ standard library only (core/README.md).
add_library(embody_core STATIC
  src/balance.cpp
  src/body_profile.cpp
  src/body_solver.cpp
  src/gait.cpp
  src/gait_timing.cpp
  src/limbs.cpp
  src/match_features.cpp
  src/match_gait.cpp
  src/motion_database.cpp
  src/skeleton.cpp
  src/solver_params.cpp
  src/tracking_filter.cpp
  src/tracking_input.cpp
  src/trunk.cpp
  src/two_bone_ik.cpp)
add_library(embody::core ALIAS embody_core)
target_include_directories(embody_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(embody_core PUBLIC glm::glm PRIVATE embody_options)
target_compile_features(embody_core PUBLIC cxx_std_20)

# embody_mocap: the BVH reader and the tracks derived from it; its own library beside the solver.
add_subdirectory(mocap)
# embody_motion_db: the match gait's database built from captured clips (core + mocap).
add_subdirectory(motion_db)
