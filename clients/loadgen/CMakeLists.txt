# embody-loadgen: the load-test harness (docs/performance.md). One process, Asio, a few
# io threads, thousands of embody_client::Connection instances.
add_library(embody_loadgen_lib STATIC src/stats.cpp src/options.cpp)
target_include_directories(embody_loadgen_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(embody_loadgen_lib PRIVATE embody_client embody_options)  # cli.h
target_compile_features(embody_loadgen_lib PUBLIC cxx_std_20)

add_executable(embody-loadgen src/main.cpp)
target_link_libraries(embody-loadgen PRIVATE embody_loadgen_lib embody_client embody_replay_lib
                      nlohmann_json::nlohmann_json embody_options)
target_compile_definitions(embody-loadgen PRIVATE
  EMBODY_DEFAULT_MOCAP_DIR="${PROJECT_SOURCE_DIR}/data/mocap")
