cmake_minimum_required(VERSION 3.25)
# C is needed: VTK's CMake config pulls in MPI's C target.
project(meltsim VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(MELTSIM_BUILD_TESTS "Build the test suite" ON)
option(MELTSIM_BUILD_BENCH "Build the benchmarks" ON)
# Use this CPU's vector units (AVX2/AVX-512, FMA). Turn off to build a binary for other machines
# (e.g. a cluster's login node compiling for different compute nodes).
option(MELTSIM_NATIVE "Optimise for the build machine's CPU (-march=native)" ON)
# Only the libFuzzer targets of tests/fuzz (clang), with ASan and UBSan; see scripts/fuzz.
option(MELTSIM_FUZZ "Build the fuzz targets only (clang: -fsanitize=fuzzer,address,undefined)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(MeltsimDependencies)
include(MeltsimEmbed)

add_compile_options(-Wall -Wextra)
# For every target alike: Eigen's fixed-size types change their alignment (and so the layout of
# structs holding them) with the vector instructions enabled, so all code must agree.
if(MELTSIM_NATIVE)
  add_compile_options(-march=native)
endif()
# No errno from sqrt: the compiler uses the instruction without a library fallback.
add_compile_options(-fno-math-errno)

if(MELTSIM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MELTSIM_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Any UB aborts, so libFuzzer sees it as a crash and keeps the input.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
  add_subdirectory(geometry)
  add_subdirectory(solver)
  add_subdirectory(tests/fuzz)
  return()
endif()

add_subdirectory(geometry)
add_subdirectory(solver)
add_subdirectory(postprocess)
add_subdirectory(studies)
add_subdirectory(app)

if(MELTSIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MELTSIM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
