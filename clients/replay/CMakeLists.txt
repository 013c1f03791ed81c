# embody_replay_lib: mocap clips as protocol pose tracks (through embody_mocap, core/mocap);
# also the pose source of embody-loadgen. embody-replay: the bots.
add_library(embody_replay_lib STATIC src/mocap_track.cpp)
target_include_directories(embody_replay_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(embody_replay_lib PUBLIC embody_proto PRIVATE embody_mocap embody_options)

add_executable(embody-replay src/main.cpp)
target_link_libraries(embody-replay PRIVATE embody_replay_lib embody_client embody_options)
install(TARGETS embody-replay RUNTIME DESTINATION bin)
