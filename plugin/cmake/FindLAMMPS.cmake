# Finds the LAMMPS shipped by the PyPI `lammps` wheel.
#
# The wheel installs LAMMPSConfig.cmake under <site-packages>/lammps/cmake/LAMMPS,
# but its target file computes the install prefix four levels up, as for a
# <prefix>/lib/cmake/LAMMPS install, and so points one level too high. This
# module builds the same imported target from the wheel's real layout.
#
# Input:  LAMMPS_ROOT  the wheel's package folder (<site-packages>/lammps);
#                      found with the Python interpreter Python3_EXECUTABLE if unset.
# Output: LAMMPS_FOUND, LAMMPS_VERSION, LAMMPS_INCLUDE_DIR, LAMMPS_LIBRARY and
#         the target LAMMPS::lammps.

if(NOT LAMMPS_ROOT)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  # find_spec only locates the package: importing it would need libmpi on the loader path
  execute_process(
    COMMAND "${Python3_EXECUTABLE}" -c
            "import importlib.util as u; print(u.find_spec('lammps').submodule_search_locations[0])"
    OUTPUT_VARIABLE LAMMPS_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE
    RESULT_VARIABLE _spg_py_rc)
endif()

find_path(LAMMPS_INCLUDE_DIR lammps.h PATHS "${LAMMPS_ROOT}/include/lammps" NO_DEFAULT_PATH)
find_library(LAMMPS_LIBRARY NAMES liblammps.so.0 lammps PATHS "${LAMMPS_ROOT}" NO_DEFAULT_PATH)
if(EXISTS "${LAMMPS_ROOT}/cmake/LAMMPS/LAMMPSConfigVersion.cmake")
  file(STRINGS "${LAMMPS_ROOT}/cmake/LAMMPS/LAMMPSConfigVersion.cmake" _spg_ver
       REGEX "set\\(PACKAGE_VERSION \"")
  string(REGEX MATCH "[0-9.]+" LAMMPS_VERSION "${_spg_ver}")
endif()

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(LAMMPS
  REQUIRED_VARS LAMMPS_LIBRARY LAMMPS_INCLUDE_DIR LAMMPS_VERSION
  VERSION_VAR LAMMPS_VERSION)

if(LAMMPS_FOUND AND NOT TARGET LAMMPS::lammps)
  # the wheel's liblammps is built with MPI (PyPI mpich) and OpenMP
  find_package(MPI REQUIRED COMPONENTS CXX)
  find_package(OpenMP REQUIRED COMPONENTS CXX)
  add_library(LAMMPS::lammps SHARED IMPORTED)
  set_target_properties(LAMMPS::lammps PROPERTIES
    IMPORTED_LOCATION "${LAMMPS_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${LAMMPS_INCLUDE_DIR}"
    INTERFACE_COMPILE_DEFINITIONS "LAMMPS_SMALLBIG"
    INTERFACE_LINK_LIBRARIES "MPI::MPI_CXX")
endif()
