# The pybind11 extension stridemap._core: thin bindings over stridemap_core, in a tree
# that mirrors cpp/include/stridemap/ (core, hybrid, analysis, control, models, dynamics),
# one init_X() per area, each called once by src/module.cpp.
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
pybind11_add_module(_core MODULE
  src/module.cpp
  src/core/errors.cpp src/core/interrupt.cpp
  src/hybrid/hybrid_system.cpp
  src/models/slip_bounding.cpp src/models/minitaur.cpp src/models/pronking.cpp
  src/control/controllers.cpp
  src/analysis/analysis.cpp
  src/dynamics/constrained_dynamics.cpp)
target_include_directories(_core PRIVATE src)
target_link_libraries(_core PRIVATE stridemap_core)
if(STRIDEMAP_STATIC_CXX_RUNTIME)
  # --exclude-libs: the copies of libstdc++ and libgcc are not exported, so that _core's calls
  # bind to them even where another module has put a libstdc++ in the global scope.
  target_link_options(_core PRIVATE -static-libstdc++ -static-libgcc
                      "LINKER:--exclude-libs,libstdc++.a:libgcc.a:libgcc_eh.a")
endif()
install(TARGETS _core LIBRARY DESTINATION stridemap)

# The public extension point (docs/adding_a_model.md): the headers, the core library
# and a CMake package config ship inside the package, so that a model written outside
# this tree builds against them: find_package(stridemap CONFIG) with
# stridemap_DIR = stridemap.cmake_dir(), then link stridemap::core.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/cpp/include/ DESTINATION stridemap/include)
target_include_directories(stridemap_core INTERFACE $<INSTALL_INTERFACE:stridemap/include>)
set_target_properties(stridemap_core PROPERTIES EXPORT_NAME core)
install(TARGETS stridemap_core EXPORT stridemapTargets ARCHIVE DESTINATION stridemap/lib)
install(EXPORT stridemapTargets NAMESPACE stridemap:: DESTINATION stridemap/lib/cmake/stridemap)
install(FILES ${PROJECT_SOURCE_DIR}/cmake/stridemapConfig.cmake DESTINATION stridemap/lib/cmake/stridemap)
