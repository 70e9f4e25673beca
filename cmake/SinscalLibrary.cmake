# sinscal_add_library(NAME DEPS...): a library from every src/*.cpp of the calling folder, with its
# public headers in include/. Folders without sources yet become header-only INTERFACE targets.
# Each library is installed with its headers and exported as sinscal::<short name> (sinscal_filter
# becomes sinscal::filter) in the CMake package of cmake/sinscalConfig.cmake.in.
include(GNUInstallDirs)

function(sinscal_add_library name)
  cmake_parse_arguments(ARG "" "" "PUBLIC_DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  string(REGEX REPLACE "^sinscal_" "" short_name ${name})
  set(include_dirs $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  if(sources)
    add_library(${name} ${sources})
    target_include_directories(${name} PUBLIC ${include_dirs})
    target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE $<BUILD_INTERFACE:sinscal_options>)
  else()
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${include_dirs})
    target_link_libraries(${name} INTERFACE ${ARG_PUBLIC_DEPS})
  endif()
  set_target_properties(${name} PROPERTIES EXPORT_NAME ${short_name})
  add_library(sinscal::${short_name} ALIAS ${name})
  install(TARGETS ${name} EXPORT sinscalTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development)
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT development)
endfunction()
