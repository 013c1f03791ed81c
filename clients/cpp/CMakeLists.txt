# embody_client: the C++ client library (docs in include/embody/client/client.h). Depends on proto
# and Boost.Beast/Asio (+ OpenSSL for wss://); never on core/ or server/.
add_library(embody_client STATIC
  src/url.cpp
  src/backoff.cpp
  src/cli.cpp
  src/connection.cpp   # the one Beast translation unit
  src/client.cpp)
add_library(embody::client ALIAS embody_client)
target_include_directories(embody_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(embody_client
  PUBLIC embody_proto Boost::headers Threads::Threads
  PRIVATE OpenSSL::SSL OpenSSL::Crypto embody_options)
target_compile_definitions(embody_client PUBLIC BOOST_ASIO_NO_DEPRECATED)
target_compile_features(embody_client PUBLIC cxx_std_20)

add_executable(embody-client-example example/example.cpp)
target_link_libraries(embody-client-example PRIVATE embody_client embody_options)
