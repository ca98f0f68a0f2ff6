# SPG plugin for LAMMPS. GPL-2.0-or-later.
#
# Builds spgplugin.so against the LAMMPS of the PyPI `lammps` wheel:
#   cmake -S plugin -B build/plugin-build -DPython3_EXECUTABLE=.venv/bin/python
# (or -DLAMMPS_ROOT=<site-packages>/lammps); see cmake/FindLAMMPS.cmake.
cmake_minimum_required(VERSION 3.16)
project(spgplugin LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
find_package(LAMMPS MODULE REQUIRED)

# The plugin loader compares this string with the running LAMMPS
# (e.g. "22 Jul 2025"); derive it from the package version 2025.7.22[.N].
string(REGEX MATCH "^([0-9]+)\\.([0-9]+)\\.([0-9]+)" _v "${LAMMPS_VERSION}")
set(_months Jan Feb Mar Apr May Jun Jul Aug Sep Oct Nov Dec)
math(EXPR _mi "${CMAKE_MATCH_2} - 1")
list(GET _months ${_mi} _month)
set(SPG_LAMMPS_VERSION "${CMAKE_MATCH_3} ${_month} ${CMAKE_MATCH_1}")
message(STATUS "Building the SPG plugin for LAMMPS ${SPG_LAMMPS_VERSION}")

add_library(spgplugin MODULE spg_plugin.cpp pair_spg.cpp pair_spg_stiffness.cpp
            fix_spg_overdamped.cpp fix_spg_overdamped_implicit.cpp
            fix_spg_overdamped_adaptive.cpp fix_spg_sample.cpp
            compute_spg_elastic.cpp)
target_link_libraries(spgplugin PRIVATE LAMMPS::lammps)
target_compile_definitions(spgplugin PRIVATE SPG_LAMMPS_VERSION="${SPG_LAMMPS_VERSION}")
# no errno from sqrt: lets the compiler use the bare instruction in the pair loop
target_compile_options(spgplugin PRIVATE -Wall -Wextra -O3 -fno-math-errno)
set_target_properties(spgplugin PROPERTIES PREFIX "" SUFFIX ".so")
