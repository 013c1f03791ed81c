# Every dependency comes from a Debian 12 package (installed by scripts/bootstrap); nothing is
# vendored and nothing is downloaded at configure time. docs/dependencies.md says why each is here.
find_package(glm REQUIRED)                       # libglm-dev: vector/quaternion maths for core/
find_package(nlohmann_json 3.11 REQUIRED)        # nlohmann-json3-dev: JSON control messages
find_package(Threads REQUIRED)
if(EMBODY_BUILD_SERVER OR EMBODY_BUILD_CLIENTS)
  find_package(Boost 1.81 EXACT REQUIRED)        # libboost1.81-dev: Beast + Asio, header-only
  find_package(OpenSSL REQUIRED)                 # libssl-dev: TLS (wss://) and HMAC-SHA256 tokens
endif()
if(EMBODY_BUILD_CLIENTS)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(HIDAPI REQUIRED IMPORTED_TARGET hidapi-hidraw)  # libhidapi-dev
endif()
if(EMBODY_BUILD_TESTS)
  find_package(GTest REQUIRED)                   # libgtest-dev
  include(GoogleTest)
endif()
if(EMBODY_BUILD_BENCH)
  find_package(benchmark REQUIRED)               # libbenchmark-dev
endif()
