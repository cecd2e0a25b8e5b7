cmake_minimum_required(VERSION 3.18)
project(stridemap VERSION 0.1.0 LANGUAGES CXX)

# stridemap: hybrid integration, Poincare return maps with exact Jacobians, and
# quadruped gait models. The numerical core (stridemap_core) is plain C++; the
# pybind11 module and the gtest executables both link it.

option(STRIDEMAP_BUILD_PYTHON "Build the pybind11 extension module" ON)
option(STRIDEMAP_BUILD_TESTS "Build the gtest suite (run through ctest)" OFF)
option(STRIDEMAP_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
# Wheels (scripts/build_wheel.sh): libstdc++ and libgcc linked into the extension module,
# their symbols kept local, so that the wheel needs no C++ runtime on the installing machine.
option(STRIDEMAP_STATIC_CXX_RUNTIME "Link the C++ runtime statically into the extension module" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

if(STRIDEMAP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED)
find_package(NLopt 2.7 REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(cpp)

if(STRIDEMAP_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(STRIDEMAP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests/cpp)
endif()

option(STRIDEMAP_BUILD_BENCHMARKS "Build the C++ benchmark executable (benchmarks/cpp)" OFF)
if(STRIDEMAP_BUILD_BENCHMARKS)
  add_executable(bench_core benchmarks/cpp/bench_core.cpp)
  target_link_libraries(bench_core PRIVATE stridemap_core)
endif()
