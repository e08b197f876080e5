# raslam_add_module(NAME SOURCES <src...> [PUBLIC_DEPS <targets...>] [PRIVATE_DEPS <targets...>])
# Declares the library target raslam_<NAME> with alias raslam::<NAME>, public headers in
# modules/<NAME>/include, warnings on for our code, and installs it into the raslamTargets export.
function(raslam_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target raslam_${name})
  add_library(${target} ${ARG_SOURCES})
  add_library(raslam::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME raslam_${name})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_options(${target} PRIVATE ${RASLAM_WARNING_FLAGS})
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  if(RASLAM_SANITIZER_LINK_OPTIONS)
    target_link_options(${target} INTERFACE ${RASLAM_SANITIZER_LINK_OPTIONS})
  endif()
  install(TARGETS ${target} EXPORT raslamTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/raslam DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()
