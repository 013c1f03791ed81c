# Benchmarks of core/ (bench/README.md has the commands and the measured figures).
add_library(embody_bench_input INTERFACE)
target_include_directories(embody_bench_input INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

add_executable(embody_core_bench body_solver_bench.cpp)
target_link_libraries(embody_core_bench PRIVATE embody_core embody_bench_input benchmark::benchmark
                      embody_options)
if(TARGET embody_motion_db)
  # The match benchmark's database is built from the bundled clips at start-up (core/motion_db).
  target_link_libraries(embody_core_bench PRIVATE embody_motion_db)
  target_compile_definitions(embody_core_bench PRIVATE EMBODY_BENCH_MATCH
    EMBODY_MOCAP_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../data/mocap")
endif()

# A plain program for valgrind --tool=callgrind: runs a fixed number of avatar-ticks.
add_executable(embody_core_tick_count tick_count.cpp)
target_link_libraries(embody_core_tick_count PRIVATE embody_core embody_bench_input embody_options)
