# Tests of tools/eval (embody-eval): the metrics, the command line, and an accuracy regression of
# the solver on real motion capture (docs/accuracy.md). The BVH reader and the ground truth are
# core/mocap's, tested in tests/core/mocap; its tiny_bvh.h writes the small clips used here too.
if(NOT TARGET embody_eval_lib)
  return()
endif()
set(EMBODY_TINY_BVH_DIR ${PROJECT_SOURCE_DIR}/tests/core/mocap)

add_executable(eval_lib_test metrics_test.cpp statue_test.cpp)
target_link_libraries(eval_lib_test PRIVATE embody_eval_lib embody_test_support)
target_compile_definitions(eval_lib_test PRIVATE EMBODY_MOCAP_DIR="${PROJECT_SOURCE_DIR}/data/mocap")
gtest_discover_tests(eval_lib_test DISCOVERY_TIMEOUT 60)

if(TARGET embody-eval)
  # embody-eval end to end, on a tiny MB-named clip the test writes.
  add_executable(eval_cli_test eval_cli_test.cpp)
  target_link_libraries(eval_cli_test PRIVATE embody_test_support nlohmann_json::nlohmann_json)
  target_include_directories(eval_cli_test PRIVATE ${EMBODY_TINY_BVH_DIR})
  target_compile_definitions(eval_cli_test PRIVATE EMBODY_EVAL_BINARY="$<TARGET_FILE:embody-eval>")
  add_dependencies(eval_cli_test embody-eval)
  gtest_discover_tests(eval_cli_test DISCOVERY_TIMEOUT 60)

  # Accuracy regression: the held-out subject 005 in every mode and a few in-sample clips,
  # thresholds a little looser than measured (docs/accuracy.md).
  add_executable(eval_accuracy_test accuracy_regression_test.cpp)
  target_link_libraries(eval_accuracy_test PRIVATE embody_eval_solve embody_test_support)
  target_compile_definitions(eval_accuracy_test PRIVATE
    EMBODY_MOCAP_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../data/mocap")
  gtest_discover_tests(eval_accuracy_test DISCOVERY_TIMEOUT 60)

  # The solver driver's measured-body protocol (embody-eval --body measured).
  add_executable(eval_solve_test solve_test.cpp)
  target_link_libraries(eval_solve_test PRIVATE embody_eval_solve embody_test_support)
  target_include_directories(eval_solve_test PRIVATE ${EMBODY_TINY_BVH_DIR})
  gtest_discover_tests(eval_solve_test DISCOVERY_TIMEOUT 60)

  # tools/eval/tune.py (the parameter search of docs/solver.md, "Tuning the preset"), three
  # iterations, with held-out scores.
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME tools.tune_search
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tune_test.py
                     $<TARGET_FILE:embody-eval>)
    set_tests_properties(tools.tune_search PROPERTIES TIMEOUT 120)
    # The leave-one-subject-out split (tools/eval/corpus.py) and tune.py --loso on a tiny manifest.
    add_test(NAME tools.tune_folds
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tune_folds_test.py
                     $<TARGET_FILE:embody-eval>)
    set_tests_properties(tools.tune_folds PROPERTIES TIMEOUT 60)
    # tools/eval/dump_report.py (the per-joint and gait-phase figures of docs/accuracy.md).
    add_test(NAME tools.dump_report
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dump_report_test.py
                     $<TARGET_FILE:embody-eval>)
    set_tests_properties(tools.dump_report PROPERTIES TIMEOUT 120)
    # tools/eval/match_loso.py's floor-free step count and cadence (docs/motion-matching.md).
    add_test(NAME tools.match_loso
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/match_loso_test.py)
    set_tests_properties(tools.match_loso PROPERTIES TIMEOUT 60)
  endif()
endif()
