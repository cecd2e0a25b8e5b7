# The pybind11 extension stridemap._core: thin bindings over stridemap_core,
# one source file per area of the core.
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
pybind11_add_module(_core MODULE
  src/module.cpp src/errors.cpp src/hybrid.cpp src/analysis.cpp src/models.cpp src/control.cpp
  src/minitaur.cpp src/pronking.cpp src/constrained.cpp src/interrupt.cpp)
target_link_libraries(_core PRIVATE stridemap_core)
install(TARGETS _core LIBRARY DESTINATION stridemap)
