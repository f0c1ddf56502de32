# meshbits_find(<module-variable> <package> [find_package arguments...])
# Finds a dependency of an optional module. In the top-level build a missing package is an error;
# as a subproject (add_subdirectory) the module is turned off with a message, so that a consumer of
# only the header-only core configures without any heavy dependency.
macro(meshbits_find module_var package)
  if(${module_var})
    if(PROJECT_IS_TOP_LEVEL)
      find_package(${package} ${ARGN} REQUIRED)
    else()
      find_package(${package} ${ARGN} QUIET)
      if(NOT ${package}_FOUND)
        message(STATUS "meshbits: ${package} not found: ${module_var} turned off")
        set(${module_var} OFF)
      endif()
    endif()
  endif()
endmacro()

# meshbits_find_optional(<package> <what it adds> [find_package arguments...])
# A dependency that adds a feature to a module that works without it (the files that need it are
# refused with a message saying so): looked for quietly, reported when missing.
macro(meshbits_find_optional package what)
  find_package(${package} ${ARGN} QUIET)
  if(NOT ${package}_FOUND)
    message(STATUS "meshbits: ${package} not found: no ${what}")
  endif()
endmacro()

# Adds a library target `meshbits_<name>` with alias `meshbits::<name>` and export name <name>.
function(meshbits_add_library name)
  add_library(meshbits_${name} ${ARGN})
  add_library(meshbits::${name} ALIAS meshbits_${name})
  set_target_properties(meshbits_${name} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  set_property(GLOBAL APPEND PROPERTY MESHBITS_EXPORTED_TARGETS meshbits_${name})
endfunction()
