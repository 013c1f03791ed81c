# Compiler settings shared by every Embody target, through the interface target embody_options.
#
# Determinism (docs/conventions.md): no -ffast-math, no -march=native, and -ffp-contract=off so GCC
# does not fuse multiply-adds differently between builds; the solver's output must be bit-identical
# for the same inputs on every preset.
add_library(embody_options INTERFACE)
target_compile_options(embody_options INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -ffp-contract=off)
if(EMBODY_WERROR)
  target_compile_options(embody_options INTERFACE -Werror)
endif()
if(EMBODY_SANITIZE)
  target_compile_options(embody_options INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(embody_options INTERFACE -fsanitize=address,undefined)
endif()
