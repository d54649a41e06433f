# Finds the parts of SuiteSparse that sigmad uses (Debian's libsuitesparse-dev
# ships no CMake package config). Defines the imported targets
#   SuiteSparse::CHOLMOD  SuiteSparse::CCOLAMD
include(FindPackageHandleStandardArgs)

find_path(SuiteSparse_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(SuiteSparse_CHOLMOD_LIBRARY cholmod)
find_library(SuiteSparse_CCOLAMD_LIBRARY ccolamd)
find_library(SuiteSparse_CONFIG_LIBRARY suitesparseconfig)

find_package_handle_standard_args(SuiteSparse
  REQUIRED_VARS SuiteSparse_INCLUDE_DIR SuiteSparse_CHOLMOD_LIBRARY
                SuiteSparse_CCOLAMD_LIBRARY SuiteSparse_CONFIG_LIBRARY)

if(SuiteSparse_FOUND)
  foreach(part CHOLMOD CCOLAMD)
    if(NOT TARGET SuiteSparse::${part})
      add_library(SuiteSparse::${part} UNKNOWN IMPORTED)
      set_target_properties(SuiteSparse::${part} PROPERTIES
        IMPORTED_LOCATION "${SuiteSparse_${part}_LIBRARY}"
        INTERFACE_INCLUDE_DIRECTORIES "${SuiteSparse_INCLUDE_DIR}"
        INTERFACE_LINK_LIBRARIES "${SuiteSparse_CONFIG_LIBRARY}")
    endif()
  endforeach()
endif()
mark_as_advanced(SuiteSparse_INCLUDE_DIR SuiteSparse_CHOLMOD_LIBRARY
                 SuiteSparse_CCOLAMD_LIBRARY SuiteSparse_CONFIG_LIBRARY)
