# The session state-machine fuzzer (EMBODY_FUZZ=ON, clang++-14, a separate build dir; run by
# scripts/fuzz-smoke). It compiles the few net/ sources a session needs (not embody_net: the
# listener, HTTP and the two real stream instantiations are the slowest files to build with
# sanitizers and the fuzzer never runs them). The simulation gets coverage instrumentation so
# libFuzzer sees inside the pose guard and the hub; core (the solver) is sanitised but not
# instrumented, so the fuzzer spends its effort on the state machine, not on solver branches.
target_compile_options(embody_sim PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
target_compile_options(embody_core PRIVATE -fsanitize=address,undefined)
add_executable(embody-server-fuzz-session fuzz_session.cpp
  ../net/shared_state.cpp ../net/request.cpp ../net/token.cpp ../net/static_files.cpp)
target_include_directories(embody-server-fuzz-session PRIVATE ${PROJECT_SOURCE_DIR}/server)
target_link_libraries(embody-server-fuzz-session PRIVATE embody_sim Boost::headers OpenSSL::SSL
                      OpenSSL::Crypto embody_options)
target_compile_definitions(embody-server-fuzz-session PRIVATE BOOST_ASIO_NO_DEPRECATED)
target_compile_options(embody-server-fuzz-session PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(embody-server-fuzz-session PRIVATE -fsanitize=fuzzer,address,undefined)

# embody-server built with AddressSanitizer and UBSan, for the soak (tests/server/faults/soak.py,
# scripts/asan-soak). It shares this build's sanitised simulation and core; the network layer is
# compiled here with line tables only (-gline-tables-only, enough for a sanitizer's stack) and
# -O1, which keeps the Beast files' build inside the CI budget on two cores.
add_executable(embody-server-asan ../main.cpp
  ../net/net_server.cpp ../net/listener.cpp ../net/http_session.cpp ../net/avatar_session.cpp
  ../net/room_fanout.cpp ../net/shared_state.cpp ../net/request.cpp ../net/token.cpp
  ../net/static_files.cpp)
target_include_directories(embody-server-asan PRIVATE ${PROJECT_SOURCE_DIR}/server)
target_link_libraries(embody-server-asan PRIVATE embody_sim embody_motion_db Boost::headers
                      OpenSSL::SSL OpenSSL::Crypto Threads::Threads embody_options)
target_compile_definitions(embody-server-asan PRIVATE BOOST_ASIO_NO_DEPRECATED)
target_compile_options(embody-server-asan PRIVATE -fsanitize=address,undefined
                       -fno-omit-frame-pointer -O1 -gline-tables-only)
target_link_options(embody-server-asan PRIVATE -fsanitize=address,undefined)
