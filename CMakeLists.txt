cmake_minimum_required(VERSION 3.22)
project(nurbs_atlas VERSION 0.1.0 LANGUAGES CXX)

# NURBS Atlas: texture atlases directly from trimmed NURBS models.
# Everything comes from Debian's packages (scripts/setup.sh installs them).

option(NURBS_ATLAS_PYTHON "Build the Python extension into addon/nurbs_atlas/" ON)
option(NURBS_ATLAS_TESTS "Build the Catch2 tests and register all tests with CTest" ON)
option(NURBS_ATLAS_BLENDER_TESTS "Register the headless Blender tests (needs /usr/bin/blender)" ON)
option(NURBS_ATLAS_CAD "Build the Open CASCADE reader (native/cad)" ON)
option(NURBS_ATLAS_SUBD "Build the OpenSubdiv bridge (native/subd)" ON)
option(NURBS_ATLAS_FUZZ "Build the libFuzzer targets (clang; scripts/fuzz.sh)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
# The sewing pattern and pictures: Clipper (libpolyclipping-dev), dxflib (libdxflib-dev), libpng (libpng-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(polyclipping REQUIRED IMPORTED_TARGET polyclipping)
pkg_check_modules(dxflib REQUIRED IMPORTED_TARGET dxflib)
pkg_check_modules(libpng REQUIRED IMPORTED_TARGET libpng)

# Blender's Python is Debian's /usr/bin/python3; the python3 first on PATH may be another one.
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python the extension is built for (Blender's)")
set(PYTHON_EXECUTABLE ${Python_EXECUTABLE} CACHE FILEPATH "" FORCE)
set(PYBIND11_FINDPYTHON ON)
if(NURBS_ATLAS_PYTHON)
  find_package(Python 3.11 EXACT REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 2.10 CONFIG REQUIRED)
endif()
if(NURBS_ATLAS_CAD)
  find_package(OpenCASCADE CONFIG REQUIRED)
endif()
if(NURBS_ATLAS_SUBD)
  # Debian's OpenSubdivConfig.cmake names static archives the package does not ship
  # (libosdCPU.a), so find the shared library and headers directly.
  find_library(OSD_CPU_LIBRARY osdCPU REQUIRED)
  find_path(OSD_INCLUDE_DIR opensubdiv/far/topologyRefiner.h REQUIRED)
  add_library(OpenSubdiv_osdCPU INTERFACE)
  target_link_libraries(OpenSubdiv_osdCPU INTERFACE ${OSD_CPU_LIBRARY})
  target_include_directories(OpenSubdiv_osdCPU INTERFACE ${OSD_INCLUDE_DIR})
endif()
if(NURBS_ATLAS_TESTS)
  find_package(Catch2 2 REQUIRED)
endif()

# Warnings for our own code only.
set(NURBS_ATLAS_WARNINGS -Wall -Wextra -Wpedantic)

add_subdirectory(native)

if(NURBS_ATLAS_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(NURBS_ATLAS_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# The nesting benchmark against libnest2d (libnest2d-dev, header-only, with libnlopt-cxx-dev):
# built when both are there (the sanitizer build leaves it out: no test runs it). Debian's
# Libnest2DConfig.cmake rejects its own Findclipper (a name mismatch), so the headers are used
# directly with the definitions it would set.
option(NURBS_ATLAS_BENCH_NESTING "Build the nesting benchmark against libnest2d" ON)
pkg_check_modules(nlopt_cxx QUIET IMPORTED_TARGET nlopt_cxx)
if(NURBS_ATLAS_BENCH_NESTING AND nlopt_cxx_FOUND AND EXISTS /usr/include/libnest2d/libnest2d.hpp)
  add_executable(nurbs-atlas-bench-nesting bench/nesting.cpp)
  target_compile_definitions(nurbs-atlas-bench-nesting PRIVATE
    LIBNEST2D_THREADING_std LIBNEST2D_GEOMETRIES_clipper LIBNEST2D_OPTIMIZER_nlopt)
  target_link_libraries(nurbs-atlas-bench-nesting PRIVATE nurbs_atlas_core PkgConfig::polyclipping PkgConfig::nlopt_cxx)
  if(TARGET nurbs_atlas_cad)
    target_link_libraries(nurbs-atlas-bench-nesting PRIVATE nurbs_atlas_cad)
    target_compile_definitions(nurbs-atlas-bench-nesting PRIVATE NURBS_ATLAS_HAS_CAD=1)
  endif()
  set_target_properties(nurbs-atlas-bench-nesting PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/native)
endif()
