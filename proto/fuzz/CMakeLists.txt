# libFuzzer targets (EMBODY_FUZZ=ON, clang++-14, in a separate build dir; see proto/README.md).
# The library itself gets coverage instrumentation so libFuzzer can see inside the decoders.
target_compile_options(embody_proto PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
foreach(target binary text)
  add_executable(embody-proto-fuzz-${target} fuzz_${target}.cpp)
  target_link_libraries(embody-proto-fuzz-${target} PRIVATE embody_proto embody_options)
  target_compile_options(embody-proto-fuzz-${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(embody-proto-fuzz-${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
