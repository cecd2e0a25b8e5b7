# The test-only hopper, built as its own project against an installed stridemap:
#   cmake -S tests/models/hopper -B build/test-hopper \
#     -Dstridemap_DIR=$(python -c "import stridemap; print(stridemap.cmake_dir())") \
#     -Dpybind11_DIR=$(python -m pybind11 --cmakedir) -DPython_EXECUTABLE=$(which python)
# (tests/python/test_extension_model.py does this).
cmake_minimum_required(VERSION 3.18)
project(stridemap_test_hopper LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
find_package(stridemap CONFIG REQUIRED)
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
pybind11_add_module(_hopper MODULE hopper.cpp hopper_module.cpp)
target_link_libraries(_hopper PRIVATE stridemap::core)
