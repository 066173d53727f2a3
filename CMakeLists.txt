cmake_minimum_required(VERSION 3.25)
project(mppi_drone VERSION 0.1.0 LANGUAGES CXX)

# ---- options -------------------------------------------------------------------------------
set(MPPI_WITH_CUDA "AUTO" CACHE STRING "Build the CUDA backend: AUTO (when nvcc is found), ON, OFF")
set_property(CACHE MPPI_WITH_CUDA PROPERTY STRINGS AUTO ON OFF)
# AVX2+FMA is on every x86 server CPU of the last decade and lets the CPU rollout loop vectorize;
# set to "" for a portable baseline build.
set(MPPI_CPU_ARCH "x86-64-v3" CACHE STRING "-march value for the project's own targets (empty: compiler default)")
option(MPPI_WARNINGS_AS_ERRORS "Treat warnings in the project's own targets as errors" OFF)
option(MPPI_FUZZ "Build the libFuzzer targets in fuzz/ (clang; everything with ASan + UBSan)" OFF)
include(CTest)  # defines BUILD_TESTING

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# ---- CUDA (optional) -----------------------------------------------------------------------
include(CheckLanguage)
set(MPPI_HAVE_CUDA OFF)
if(NOT MPPI_WITH_CUDA STREQUAL "OFF")
  if(NOT DEFINED CMAKE_CUDA_COMPILER AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
  endif()
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES 90)  # H100 / H200; override with -DCMAKE_CUDA_ARCHITECTURES=...
    endif()
    enable_language(CUDA)
    set(CMAKE_CUDA_STANDARD 17)
    set(CMAKE_CUDA_STANDARD_REQUIRED ON)
    set(MPPI_HAVE_CUDA ON)
    find_package(CUDAToolkit REQUIRED)
    message(STATUS "mppi: CUDA backend enabled (nvcc ${CMAKE_CUDA_COMPILER_VERSION}, arch ${CMAKE_CUDA_ARCHITECTURES})")
  elseif(MPPI_WITH_CUDA STREQUAL "ON")
    message(FATAL_ERROR "MPPI_WITH_CUDA=ON but no CUDA compiler was found")
  else()
    message(STATUS "mppi: nvcc not found, CUDA backend disabled")
  endif()
endif()

# ---- dependencies (Debian 12 packages, installed by scripts/setup.sh) -----------------------
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(prometheus-cpp CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(SQLiteCpp CONFIG REQUIRED)
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)

# Warnings for the project's own targets only (no directory-wide flags).
add_library(mppi_warnings INTERFACE)
target_compile_options(mppi_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion>
  $<$<AND:$<COMPILE_LANGUAGE:CXX>,$<BOOL:${MPPI_WARNINGS_AS_ERRORS}>>:-Werror>)
add_library(mppi_cpu_arch INTERFACE)
if(MPPI_CPU_ARCH)
  target_compile_options(mppi_cpu_arch INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-march=${MPPI_CPU_ARCH}>)
endif()

if(MPPI_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MPPI_FUZZ needs clang (CXX=clang++): libFuzzer is part of clang")
  endif()
  # Everything built here is instrumented, so a finding anywhere below the fuzz entry shows.
  # fuzzer-no-link: coverage feedback from every library, not only the fuzz entry files.
  add_compile_options(-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(core)
add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(db)
add_subdirectory(sim_client)
add_subdirectory(tests/support)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(MPPI_FUZZ)
  add_subdirectory(fuzz)
endif()
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_subdirectory(bench)
endif()
