# CMake package config of an installed stridemap (the core library stridemap::core and
# its headers), for models built outside the project (docs/adding_a_model.md).
include(CMakeFindDependencyMacro)
find_dependency(Eigen3 3.4 NO_MODULE)

# Installed from a wheel (scripts/build_wheel.sh), the package has SUNDIALS and NLopt beside
# it: auditwheel copied them into <site-packages>/stridemap.libs under hashed names. The
# targets the core links are then those copies, so that a model built against the wheel
# needs neither library installed and loads the very copies that stridemap._core loads.
# Elsewhere (no copy) each library is found as usual.
get_filename_component(_stridemap_bundled_dir "${CMAKE_CURRENT_LIST_DIR}/../../../../stridemap.libs" ABSOLUTE)

# Sets `var` to the bundled copy of `stem` (libnlopt matches libnlopt-1a2b3c4d.so.0.11.1, not
# libnlopt_cxx-...), or to the empty string where there is none.
function(_stridemap_bundled var stem)
  file(GLOB _copies "${_stridemap_bundled_dir}/${stem}-*.so*")
  list(LENGTH _copies _n)
  if(_n GREATER 1)
    message(FATAL_ERROR "stridemap: more than one bundled ${stem} in ${_stridemap_bundled_dir}: ${_copies}")
  endif()
  set(${var} "${_copies}" PARENT_SCOPE)
endfunction()

# Defines each target of `targets` from the bundled copy of the library of the same index in
# `stems` if every one of them is bundled; sets `var` to whether they all were.
function(_stridemap_use_bundled var targets stems)
  set(${var} FALSE PARENT_SCOPE)
  set(_locations "")
  foreach(_stem IN LISTS stems)
    _stridemap_bundled(_copy ${_stem})
    if(NOT _copy)
      return()
    endif()
    list(APPEND _locations "${_copy}")
  endforeach()
  foreach(_target _location IN ZIP_LISTS targets _locations)
    if(NOT TARGET ${_target})
      add_library(${_target} SHARED IMPORTED)
      set_target_properties(${_target} PROPERTIES IMPORTED_LOCATION "${_location}")
    endif()
  endforeach()
  set(${var} TRUE PARENT_SCOPE)
endfunction()

_stridemap_use_bundled(_stridemap_sundials_bundled
  "SUNDIALS::cvodes_shared;SUNDIALS::arkode_shared" "libsundials_cvodes;libsundials_arkode")
if(_stridemap_sundials_bundled)
  # SUNDIALS 6 builds NVECTOR serial and the fixed-point solver into each package library as
  # well: the module's linker kept only CVODES and ARKODE (--as-needed), so only they were
  # copied. A separate copy is used where there is one.
  foreach(_component nvecserial sunnonlinsolfixedpoint)
    _stridemap_use_bundled(_found "SUNDIALS::${_component}_shared" "libsundials_${_component}")
    if(NOT _found AND NOT TARGET SUNDIALS::${_component}_shared)
      add_library(SUNDIALS::${_component}_shared INTERFACE IMPORTED)
    endif()
  endforeach()
else()
  find_dependency(SUNDIALS 6.4)
endif()
# The wheel links NLopt's C library (the core calls its C API only); an ordinary build may
# have linked the C++ one.
_stridemap_use_bundled(_stridemap_nlopt_bundled "NLopt::nlopt" "libnlopt")
if(NOT _stridemap_nlopt_bundled)
  _stridemap_use_bundled(_stridemap_nlopt_bundled "NLopt::nlopt_cxx" "libnlopt_cxx")
endif()
if(NOT _stridemap_nlopt_bundled)
  find_dependency(NLopt 2.7)
endif()

find_dependency(Threads)
include("${CMAKE_CURRENT_LIST_DIR}/stridemapTargets.cmake")
