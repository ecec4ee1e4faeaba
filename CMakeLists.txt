cmake_minimum_required(VERSION 3.25)
project(modeshaper VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MODESHAPER_WERROR "Treat warnings as errors" OFF)
option(MODESHAPER_BUILD_TESTS "Build the GoogleTest suites" ON)
option(MODESHAPER_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Every compiled target of the project gets the same warning set.
add_library(modeshaper_warnings INTERFACE)
target_compile_options(modeshaper_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wnon-virtual-dtor -Wcast-align -Wunused -Woverloaded-virtual
  # GCC 12 reports false -Wrestrict positives inside std::string operator+ (GCC PR 105651).
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
if(MODESHAPER_WERROR)
  target_compile_options(modeshaper_warnings INTERFACE -Werror)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)

if(MODESHAPER_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()
if(MODESHAPER_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

add_subdirectory(engine)
add_subdirectory(idl)
add_subdirectory(service)
add_subdirectory(clients)
if(MODESHAPER_BUILD_TESTS)
  add_subdirectory(tests)
endif()
