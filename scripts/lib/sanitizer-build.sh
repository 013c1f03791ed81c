# The clang-14 build with libFuzzer and the sanitizers (build/fuzz, separate from the GCC builds):
# the proto decoders' and the session's fuzz targets and embody-server-asan. Sourced by
# scripts/fuzz-smoke and scripts/asan-soak.

# configure_sanitizer_build ROOT -> prints the build dir (FUZZ_BUILD_DIR, default ROOT/build/fuzz)
# after configuring it; on failure prints cmake's log to stderr and returns 1.
configure_sanitizer_build() {
  local root=$1 build="${FUZZ_BUILD_DIR:-$1/build/fuzz}"
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 -DEMBODY_FUZZ=ON \
    -DEMBODY_BUILD_TESTS=OFF -DEMBODY_BUILD_BENCH=OFF -DEMBODY_BUILD_SERVER=ON \
    -DEMBODY_BUILD_CLIENTS=OFF -DEMBODY_BUILD_TOOLS=OFF >"$build.configure.log" 2>&1 ||
    { cat "$build.configure.log" >&2; return 1; }
  echo "$build"
}
