cmake_minimum_required(VERSION 3.25)
project(scalestudy VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SCALESTUDY_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SCALESTUDY_BROWSER_TESTS "With the tests, build the headless-Chromium suite (tests/web)" ON)
option(SCALESTUDY_BUILD_BENCHMARKS "Build the Google Benchmark programs in bench/" ON)
option(SCALESTUDY_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(SCALESTUDY_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SCALESTUDY_TSAN "Build with ThreadSanitizer" OFF)
option(SCALESTUDY_FUZZ "Build the libFuzzer targets (clang; ASan + UBSan on everything)" OFF)
# Unity builds compile each target's sources in batches of 16 files, so the heavy headers
# (nlohmann/json, httplib, Eigen, GoogleTest) are parsed once per batch instead of once per file: a
# fresh build takes about half the time (scripts/test makes five builds). For incremental work on
# a few files, -DSCALESTUDY_UNITY_BUILD=OFF recompiles only what changed.
option(SCALESTUDY_UNITY_BUILD "Compile sources in batches (faster fresh builds)" ON)
if(SCALESTUDY_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 16)
endif()

# The learner's kernels are SIMD-bound: target x86-64-v3 (AVX2, FMA) when the build machine runs
# it, since the binary is built where it runs (README, docker/). -DSCALESTUDY_PORTABLE=ON builds
# for the x86-64 baseline instead. Results are deterministic per build; FMA changes the last bits.
option(SCALESTUDY_PORTABLE "Build for the baseline x86-64 ISA instead of x86-64-v3 when available" OFF)
if(NOT SCALESTUDY_PORTABLE AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  include(CheckCXXSourceRuns)
  set(CMAKE_REQUIRED_FLAGS "-march=x86-64-v3")
  check_cxx_source_runs("
    int main() {
      __builtin_cpu_init();
      return __builtin_cpu_supports(\"avx2\") && __builtin_cpu_supports(\"fma\") &&
             __builtin_cpu_supports(\"bmi2\") ? 0 : 1;
    }" SCALESTUDY_HOST_HAS_X86_64_V3)
  unset(CMAKE_REQUIRED_FLAGS)
  if(SCALESTUDY_HOST_HAS_X86_64_V3)
    add_compile_options(-march=x86-64-v3)
  endif()
endif()

add_compile_options(-Wall -Wextra -Wpedantic)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 reports false -Wrestrict/-Wstringop-overflow/-Warray-bounds in libstdc++'s
  # std::string at -O3 (GCC bugs 105329, 105651), depending on what a unity build inlines
  # together; they are not about our code.
  add_compile_options(-Wno-restrict -Wno-stringop-overflow -Wno-array-bounds)
endif()
if(SCALESTUDY_WERROR)
  add_compile_options(-Werror)
endif()
# Sanitizer builds: -O1 -g1, as the sanitizers' documentation advises (fast enough, exact stack
# traces from line tables), after and so instead of the build type's -O2 -g: 40 % less compile
# time, and scripts/test makes three of them.
if(SCALESTUDY_SANITIZE OR SCALESTUDY_TSAN OR SCALESTUDY_FUZZ)
  add_compile_options(-O1 -g1)
endif()
if(SCALESTUDY_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

if(SCALESTUDY_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
  # ThreadSanitizer does not model atomic_thread_fence (GCC: -Wtsan), which Asio's handler
  # invocation uses; its queues also lock mutexes, which TSan does model, so the fences go.
  add_compile_definitions(BOOST_ASIO_DISABLE_FENCED_BLOCK)
endif()
if(SCALESTUDY_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SCALESTUDY_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
  # libFuzzer's coverage only where the fuzzers' inputs are parsed: the study library, the
  # vocabulary, the request limits and the features CSV reader (server/ and learner/
  # CMakeLists.txt). scripts/test builds the fuzzers in its ASan tree, and the rest of the code,
  # which the sanitized tests run there, is not slowed by coverage counters.
  set(SCALESTUDY_FUZZ_COVERAGE -fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(base)
add_subdirectory(learner)
add_subdirectory(environments)
add_subdirectory(server)

if(SCALESTUDY_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
elseif(SCALESTUDY_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(SCALESTUDY_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
