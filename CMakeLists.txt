cmake_minimum_required(VERSION 3.25)
project(ir2l VERSION 0.1.0 LANGUAGES CXX)

# ---- options -------------------------------------------------------------------------------------
option(IR2L_NATIVE "Compile for this machine's SIMD (-march=native)" ON)
option(IR2L_FORCE_SCALAR "Portable scalar build: no -march, no auto-vectorization, no SIMD intrinsics" OFF)
option(IR2L_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(IR2L_WERROR "Treat warnings as errors" ON)
option(IR2L_BUILD_TESTS "Build the GoogleTest suite" ON)
option(IR2L_BUILD_BENCH "Build the Google Benchmark targets" ON)
option(IR2L_BOX2D_REFERENCE "Build the Box2D reference worlds (tests and benchmarks only)" ON)
option(IR2L_CUDA "Build the CUDA backend" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

include(cmake/Flags.cmake)
include(cmake/Testing.cmake)

find_package(OpenMP REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 CONFIG REQUIRED)

# ---- MPI (optional): the work queue of `ir2l sweep --mpi`, apps/sweep_mpi.cc only -----------------
find_package(MPI COMPONENTS CXX QUIET)
option(IR2L_MPI "Build the MPI work queue of ir2l sweep --mpi (default: on when MPI is found)" ${MPI_CXX_FOUND})
if(IR2L_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "IR2L_MPI is ON but no MPI for C++ was found (scripts/setup.sh installs libopenmpi-dev)")
endif()

# ---- libraries: kernels and sim are independent leaves; rl uses both; apps are thin -----------------
add_subdirectory(common)
add_subdirectory(kernels)
add_subdirectory(sim)
if(IR2L_BOX2D_REFERENCE)
  add_subdirectory(sim/reference)
endif()
add_subdirectory(io)
add_subdirectory(rl)
add_subdirectory(apps)

if(IR2L_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()

if(IR2L_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
