# embody-server: server/sim (no Boost) <- server/net (Beast, OpenSSL) <- main.
# docs/architecture.md gives the allowed edges; scripts/check_layers.py enforces them.

# The simulation: rooms, the fixed tick, pose validation, frames, record/replay, demo bots.
add_library(embody_sim STATIC
  sim/log.cpp
  sim/metrics.cpp
  sim/pose_guard.cpp
  sim/rate_budget.cpp
  sim/hub.cpp
  sim/hub_tick.cpp
  sim/recording.cpp
  sim/proportions.cpp
  sim/demo_bots.cpp
  app/config.cpp)
target_include_directories(embody_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(embody_sim PUBLIC embody_core embody_proto nlohmann_json::nlohmann_json
                      Threads::Threads PRIVATE embody_mocap embody_options)

# The network layer: the only code that includes Beast (server/README.md names each file).
add_library(embody_net STATIC
  net/net_server.cpp
  net/listener.cpp
  net/http_session.cpp
  net/avatar_session.cpp
  net/room_fanout.cpp
  net/shared_state.cpp
  net/request.cpp
  net/token.cpp
  net/static_files.cpp)
target_include_directories(embody_net PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(embody_net PUBLIC embody_sim Boost::headers OpenSSL::SSL OpenSSL::Crypto
                      Threads::Threads PRIVATE embody_options)
target_compile_definitions(embody_net PRIVATE BOOST_ASIO_NO_DEPRECATED)

add_executable(embody-server main.cpp)
target_link_libraries(embody-server PRIVATE embody_net embody_sim embody_motion_db embody_options)

if(EMBODY_FUZZ)
  add_subdirectory(fuzz)
endif()
