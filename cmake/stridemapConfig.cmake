# CMake package config of an installed stridemap (the core library stridemap::core and
# its headers), for models built outside the project (docs/adding_a_model.md).
include(CMakeFindDependencyMacro)
find_dependency(Eigen3 3.4 NO_MODULE)
find_dependency(SUNDIALS 6.4)
find_dependency(NLopt 2.7)
find_dependency(Threads)
include("${CMAKE_CURRENT_LIST_DIR}/stridemapTargets.cmake")
