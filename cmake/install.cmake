# Install rules and the CMake package (README.md, "Use as a library"):
#   include/meshbits/**                 every public header (all are standard-library only;
#                                       meshbits.h is the C API, C99)
#   lib/libmeshbits_<module>.a          the built modules; bin/meshbits (the CLI, if built)
#   lib/cmake/meshbits/                 meshbitsConfig.cmake, meshbitsConfigVersion.cmake and one
#                                       export set per module: targets meshbits::core, ::io, ::ao,
#                                       ::fracture, ::boolean_cgal (whichever are built)
#   share/pkgconfig/meshbits-core.pc    the header-only core, for build systems other than CMake
#
# Each module is a package COMPONENT: find_package(meshbits COMPONENTS core) loads only the core's
# targets and looks for no dependency. The dependencies the config file looks for are not written
# by hand: they are read from each exported target's link interface (what a consumer really links),
# mapped to packages by the table below. A link item missing from the table stops the configure.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
if(NOT MESHBITS_INSTALL)
  return()
endif()

set(MESHBITS_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/meshbits" CACHE STRING
    "Where meshbitsConfig.cmake is installed (relative to the prefix)")
mark_as_advanced(MESHBITS_INSTALL_CMAKEDIR)

# Link item (a target name, before "::" if namespaced) -> find_package arguments in the config.
set(_meshbits_dep_TinyGLTF "TinyGLTF")
set(_meshbits_dep_meshoptimizer "meshoptimizer")
set(_meshbits_dep_draco "draco")
set(_meshbits_dep_embree "embree 3")
set(_meshbits_dep_TBB "TBB")
set(_meshbits_dep_CGAL "CGAL 5.5")
set(_meshbits_dep_Threads "Threads")

# Strips the project's build-only targets from a target's link interface: meshbits_warnings only
# carries $<BUILD_INTERFACE:...> compile flags, but a static library that links it PRIVATE lists it
# as $<LINK_ONLY:meshbits_warnings>, which install(EXPORT) would refuse (it is in no export set).
# It is never a link item, so the build tree loses nothing either.
function(_meshbits_strip_build_only target)
  get_target_property(_libs ${target} INTERFACE_LINK_LIBRARIES)
  if(NOT _libs)
    return()
  endif()
  list(FILTER _libs EXCLUDE REGEX "^(\\$<LINK_ONLY:)?meshbits_warnings>?$")
  set_property(TARGET ${target} PROPERTY INTERFACE_LINK_LIBRARIES "${_libs}")
endfunction()

get_property(_meshbits_targets GLOBAL PROPERTY MESHBITS_EXPORTED_TARGETS)
set(_meshbits_components "")
set(_meshbits_component_lines "")
foreach(_target IN LISTS _meshbits_targets)
  _meshbits_strip_build_only(${_target})
  get_target_property(_component ${_target} EXPORT_NAME)
  list(APPEND _meshbits_components ${_component})

  # What the component needs in a consumer: other meshbits components and third-party packages.
  get_target_property(_libs ${_target} INTERFACE_LINK_LIBRARIES)
  set(_needs "")
  set(_deps "")
  foreach(_lib IN LISTS _libs)
    if(NOT _lib OR _lib MATCHES "BUILD_INTERFACE")
      continue()  # build-tree only (header-only private deps), not in the export
    endif()
    string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" _lib "${_lib}")
    if(_lib MATCHES "^meshbits_(.+)$")
      get_target_property(_other ${_lib} EXPORT_NAME)
      list(APPEND _needs ${_other})
      continue()
    endif()
    string(REGEX REPLACE "::.*$" "" _package "${_lib}")
    if(NOT DEFINED _meshbits_dep_${_package})
      message(FATAL_ERROR "meshbits: ${_target} links ${_lib}: name its package in cmake/install.cmake "
                          "(the table of _meshbits_dep_*) so that meshbitsConfig.cmake finds it")
    endif()
    list(APPEND _deps "${_meshbits_dep_${_package}}")
  endforeach()
  list(REMOVE_DUPLICATES _deps)
  string(REPLACE ";" " " _needs "${_needs}")
  set(_dep_text "")
  foreach(_dep IN LISTS _deps)
    string(APPEND _dep_text " \"${_dep}\"")
  endforeach()
  string(APPEND _meshbits_component_lines
    "set(_meshbits_needs_${_component} ${_needs})\nset(_meshbits_deps_${_component}${_dep_text})\n")

  install(TARGETS ${_target} EXPORT meshbits-${_component}-targets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT meshbits_development
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT meshbits_runtime
            NAMELINK_COMPONENT meshbits_development
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT meshbits_runtime)
  install(EXPORT meshbits-${_component}-targets NAMESPACE meshbits::
    DESTINATION ${MESHBITS_INSTALL_CMAKEDIR} COMPONENT meshbits_development)
endforeach()

# Every header: each is standard-library only, so one for a module that is not built costs nothing
# (meshbits.hpp includes what is there; a function resolves only with the library that defines it).
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/meshbits DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  COMPONENT meshbits_development FILES_MATCHING PATTERN "*.hpp" PATTERN "*.h")
install(FILES ${PROJECT_SOURCE_DIR}/LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/meshbits
  COMPONENT meshbits_runtime)

if(TARGET meshbits)
  install(TARGETS meshbits RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT meshbits_runtime)
endif()

string(REPLACE ";" " " MESHBITS_CONFIG_COMPONENTS "${_meshbits_components}")
set(MESHBITS_CONFIG_COMPONENT_LINES "${_meshbits_component_lines}")
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/meshbitsConfig.cmake.in
  ${PROJECT_BINARY_DIR}/meshbitsConfig.cmake INSTALL_DESTINATION ${MESHBITS_INSTALL_CMAKEDIR})
# 0.3.x is compatible with 0.3.y: before 1.0 a minor version may change the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/meshbitsConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/meshbitsConfig.cmake ${PROJECT_BINARY_DIR}/meshbitsConfigVersion.cmake
  DESTINATION ${MESHBITS_INSTALL_CMAKEDIR} COMPONENT meshbits_development)

# pkg-config for the header-only core (the compiled modules need their dependencies' own link
# lines, which CMake's package carries; pkg-config is offered for the core only).
file(RELATIVE_PATH MESHBITS_PC_TO_PREFIX /prefix/${CMAKE_INSTALL_DATADIR}/pkgconfig /prefix)
string(REGEX REPLACE "/$" "" MESHBITS_PC_TO_PREFIX "${MESHBITS_PC_TO_PREFIX}")
if(IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}")
  set(MESHBITS_PC_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}")
else()
  set(MESHBITS_PC_INCLUDEDIR "\${prefix}/${CMAKE_INSTALL_INCLUDEDIR}")
endif()
configure_file(${PROJECT_SOURCE_DIR}/cmake/meshbits-core.pc.in ${PROJECT_BINARY_DIR}/meshbits-core.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/meshbits-core.pc DESTINATION ${CMAKE_INSTALL_DATADIR}/pkgconfig
  COMPONENT meshbits_development)
