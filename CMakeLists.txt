# Embody — server-side full-body solving from three tracked points.
# The folders are the architecture; see docs/architecture.md for the allowed dependency edges.
cmake_minimum_required(VERSION 3.25)
project(Embody VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Full bodies from HMD + two controllers, solved on the server")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

option(EMBODY_BUILD_TESTS   "Build the GoogleTest suites and register them with ctest" ON)
option(EMBODY_BUILD_BENCH   "Build the Google Benchmark programs in bench/" ON)
option(EMBODY_BUILD_SERVER  "Build embody-server (needs Boost 1.81 headers and OpenSSL)" ON)
option(EMBODY_BUILD_CLIENTS "Build the C++ clients (client library, replay, loadgen, hid bridge)" ON)
option(EMBODY_BUILD_TOOLS   "Build tools/ (embody-eval, examples)" ON)
option(EMBODY_WERROR        "Treat compiler warnings as errors" OFF)
option(EMBODY_SANITIZE      "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(EMBODY_FUZZ          "Build libFuzzer targets (needs clang)" OFF)

include(EmbodyCompileOptions)
include(EmbodyDependencies)
include(EmbodyLayers)

message(STATUS "Embody ${PROJECT_VERSION} configuration:")
foreach(opt EMBODY_BUILD_TESTS EMBODY_BUILD_BENCH EMBODY_BUILD_SERVER EMBODY_BUILD_CLIENTS
            EMBODY_BUILD_TOOLS EMBODY_WERROR EMBODY_SANITIZE EMBODY_FUZZ)
  message(STATUS "  ${opt} = ${${opt}}")
endforeach()
message(STATUS "  CMAKE_BUILD_TYPE = ${CMAKE_BUILD_TYPE}")

if(EMBODY_BUILD_TESTS)
  enable_testing()
endif()

# Each part owns its CMakeLists.txt; a part that does not exist yet is skipped.
function(embody_add_part dir)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endfunction()

# The product (core, proto, server, clients) first; tools/ may use any of it, never the reverse.
embody_add_part(core)
embody_add_part(proto)
if(EMBODY_BUILD_SERVER)
  embody_add_part(server)
endif()
if(EMBODY_BUILD_CLIENTS)
  embody_add_part(clients)
endif()
if(EMBODY_BUILD_TOOLS)
  embody_add_part(tools)
endif()
if(EMBODY_BUILD_BENCH)
  embody_add_part(bench)
endif()
if(EMBODY_BUILD_TESTS)
  embody_add_part(tests)
endif()

embody_check_product_links()
