# Compiler flags shared by every target of the project, collected in one interface target.
add_library(ir2l_flags INTERFACE)
target_compile_options(ir2l_flags INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion -fno-math-errno -fno-trapping-math)
if(IR2L_WERROR)
  target_compile_options(ir2l_flags INTERFACE -Werror)
endif()

if(IR2L_FORCE_SCALAR)
  # one path for every machine: no SIMD ISA beyond the x86-64 baseline, no vectorizer
  target_compile_options(ir2l_flags INTERFACE -fno-tree-vectorize -fno-tree-slp-vectorize
    -fno-openmp-simd)
  target_compile_definitions(ir2l_flags INTERFACE IR2L_FORCE_SCALAR=1)
elseif(IR2L_NATIVE)
  target_compile_options(ir2l_flags INTERFACE -march=native -mprefer-vector-width=512)
endif()

if(CMAKE_BUILD_TYPE STREQUAL "Release")
  target_compile_options(ir2l_flags INTERFACE -O3)
endif()

if(IR2L_SANITIZE)
  target_compile_options(ir2l_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined)
  target_link_options(ir2l_flags INTERFACE -fsanitize=address,undefined)
  target_compile_definitions(ir2l_flags INTERFACE IR2L_SANITIZE=1)
endif()

