# Debian 12's OpenSubdiv CMake config references static libraries that the package does not
# ship, so find_package(OpenSubdiv) in config mode fails. This module finds the shared libraries
# and exposes the upstream target names.
find_path(OpenSubdiv_INCLUDE_DIR NAMES opensubdiv/version.h)
find_library(OpenSubdiv_osdCPU_LIBRARY NAMES osdCPU)
find_library(OpenSubdiv_osdGPU_LIBRARY NAMES osdGPU)
if(OpenSubdiv_INCLUDE_DIR AND EXISTS "${OpenSubdiv_INCLUDE_DIR}/opensubdiv/version.h")
  file(STRINGS "${OpenSubdiv_INCLUDE_DIR}/opensubdiv/version.h" _osd_version_line
       REGEX "^#define OPENSUBDIV_VERSION_NUMBER [0-9]+")
  string(REGEX REPLACE ".* ([0-9]+)$" "\\1" _osd_number "${_osd_version_line}")
  math(EXPR _osd_major "${_osd_number} / 10000")
  math(EXPR _osd_minor "(${_osd_number} / 100) % 100")
  math(EXPR _osd_patch "${_osd_number} % 100")
  set(OpenSubdiv_VERSION "${_osd_major}.${_osd_minor}.${_osd_patch}")
endif()
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(OpenSubdiv
  REQUIRED_VARS OpenSubdiv_osdCPU_LIBRARY OpenSubdiv_INCLUDE_DIR
  VERSION_VAR OpenSubdiv_VERSION)
if(OpenSubdiv_FOUND AND NOT TARGET OpenSubdiv::osdCPU)
  add_library(OpenSubdiv::osdCPU UNKNOWN IMPORTED)
  set_target_properties(OpenSubdiv::osdCPU PROPERTIES
    IMPORTED_LOCATION "${OpenSubdiv_osdCPU_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${OpenSubdiv_INCLUDE_DIR}")
endif()
if(OpenSubdiv_FOUND AND OpenSubdiv_osdGPU_LIBRARY AND NOT TARGET OpenSubdiv::osdGPU)
  add_library(OpenSubdiv::osdGPU UNKNOWN IMPORTED)
  set_target_properties(OpenSubdiv::osdGPU PROPERTIES
    IMPORTED_LOCATION "${OpenSubdiv_osdGPU_LIBRARY}"
    INTERFACE_LINK_LIBRARIES OpenSubdiv::osdCPU)
endif()
mark_as_advanced(OpenSubdiv_INCLUDE_DIR OpenSubdiv_osdCPU_LIBRARY OpenSubdiv_osdGPU_LIBRARY)
