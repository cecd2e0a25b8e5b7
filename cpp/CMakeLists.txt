# stridemap_core: the numerical core, free of Python.
file(GLOB_RECURSE STRIDEMAP_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(stridemap_core STATIC ${STRIDEMAP_CORE_SOURCES})
target_include_directories(stridemap_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(stridemap_core
  PUBLIC Eigen3::Eigen
  PRIVATE SUNDIALS::cvodes_shared SUNDIALS::arkode_shared SUNDIALS::nvecserial_shared
          SUNDIALS::sunnonlinsolfixedpoint_shared ${NLOPT_LIBRARIES} Threads::Threads)
target_compile_options(stridemap_core PRIVATE -Wall -Wextra)
