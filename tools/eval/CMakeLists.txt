# embody-eval: accuracy of the body solver against real motion capture (docs/accuracy.md).
#
# embody_eval_lib knows the metrics, the report and the sliding statue (the naive avatar) over
# captures read by embody_mocap (core/mocap); it does not depend on the solver, so it is tested on
# its own. embody_eval_solve runs embody_core over a capture.
add_library(embody_eval_lib STATIC
  src/metrics.cpp
  src/report.cpp
  src/statue.cpp)
target_include_directories(embody_eval_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(embody_eval_lib PUBLIC embody_mocap glm::glm nlohmann_json::nlohmann_json
                      PRIVATE embody_options)
target_compile_features(embody_eval_lib PUBLIC cxx_std_20)

if(TARGET embody_core)
  add_library(embody_eval_solve STATIC src/solve.cpp src/match_weights.cpp)
  target_link_libraries(embody_eval_solve PUBLIC embody_eval_lib embody_core embody_motion_db
                        PRIVATE embody_options)

  add_executable(embody-eval src/main.cpp)
  target_link_libraries(embody-eval PRIVATE embody_eval_solve embody_options)
endif()
