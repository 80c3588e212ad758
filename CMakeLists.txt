cmake_minimum_required(VERSION 3.25)
project(verbd VERSION 0.1.0 LANGUAGES CXX)

# verbd: one static library per layer folder, one `verbd` executable.
# Dependencies point one way: server -> api -> server/jobs -> storage -> core.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(VERBD_WERROR "Treat compiler warnings as errors" ON)
option(VERBD_TESTS "Build the unit and integration tests" ON)
option(VERBD_BENCH "Build the Google Benchmark programs" ON)
# libFuzzer harnesses (tests/fuzz, `make fuzz`): needs clang; every library is
# instrumented for coverage and built with ASan + UBSan.
option(VERBD_FUZZ "Build the libFuzzer harnesses (clang) instead of the tests" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12 reports `"literal" + std::string` as an overlapping memcpy at -O2
  # (GCC bug 105651, fixed in 13): a false positive inside libstdc++.
  add_compile_options(-Wno-restrict)
endif()
if(VERBD_WERROR)
  add_compile_options(-Werror)
endif()
if(VERBD_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -gline-tables-only -O1)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)

# The path of the authors' data used by data-dependent tests and benchmarks.
set(VERBD_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder with the original authors' data (kerr/, teacher/)")

add_subdirectory(core)
add_subdirectory(storage)
add_subdirectory(server/jobs)  # the job runners: below api, above storage
add_subdirectory(api)
add_subdirectory(server)

if(VERBD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(VERBD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
