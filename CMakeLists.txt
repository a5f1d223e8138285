cmake_minimum_required(VERSION 3.25)
project(gapless VERSION 0.1.0 DESCRIPTION "Edge processor for optical motion capture" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
# Strict ISO mode: GNU mode predefines the macro `linux`, which would clash with namespace hal::linux.
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(GAPLESS_BUILD_TESTS "Build the test suite" ON)
option(GAPLESS_BUILD_BENCHMARKS "Build Google Benchmark programs (host only)" ON)
option(GAPLESS_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(GAPLESS_SANITIZE "Build everything with ASan + UBSan" OFF)

if(GAPLESS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(GAPLESS_FUZZ)
  # Everything instrumented for coverage and sanitizers; only fuzz targets link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Where tests look for the shared real recordings (GAPLESS_DATA in the environment overrides it).
set(GAPLESS_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of real recordings for tests")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# Eigen's explicit SIMD rounds differently per architecture (NEON adds a 3-vector's squares as
# (x0^2 + x1^2) + x2^2 and calls fused multiply-add directly; SSE code is scalar for 3-vectors),
# so the box and the host simulator would compute different distances and take different
# engine decisions. Scalar Eigen everywhere (with -ffp-contract=off on arm64) keeps them
# bit-identical; it must be global (mixing it across libraries breaks Eigen's alignment ABI).
add_compile_definitions(EIGEN_DONT_VECTORIZE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET libgpiod>=1.6)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)

# Warnings are errors for project code only (never for third-party headers, which come in as SYSTEM).
add_library(gapless_warnings INTERFACE)
target_compile_options(gapless_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wdouble-promotion -Werror)

add_subdirectory(core)
add_subdirectory(hal)
add_subdirectory(firmware)
add_subdirectory(host_sim)

if(GAPLESS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(GAPLESS_BUILD_BENCHMARKS AND NOT CMAKE_CROSSCOMPILING)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(STATUS "Google Benchmark not found: benchmarks are not built")
  endif()
endif()

if(GAPLESS_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
