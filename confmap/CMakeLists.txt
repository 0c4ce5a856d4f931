# One static library per stage of the data flow, each linked only to the stages below it; the
# DEPENDS lists are the layering (docs/architecture.md draws it), and the LayeringIncludes test
# fails on any #include of a stage a library does not depend on. `confmap` is the umbrella that the
# apps, tests and benchmarks link.
add_library(confmap_external INTERFACE)
target_include_directories(confmap_external INTERFACE ${PROJECT_SOURCE_DIR})
target_include_directories(confmap_external SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(confmap_external INTERFACE Eigen3::Eigen ${OpenCV_LIBS} yaml-cpp spdlog::spdlog
                      nlohmann_json::nlohmann_json Threads::Threads)

set(CONFMAP_STAGE_ORDER core map tsdf mesh esdf plan stereo io eval viz sim pipeline jobs)

# confmap_add_stage(NAME SOURCES a.cc … DEPENDS lower stages…): the library confmap_NAME.
function(confmap_add_stage name)
  cmake_parse_arguments(S "" "" "SOURCES;DEPENDS" ${ARGN})
  add_library(confmap_${name} STATIC ${S_SOURCES})
  target_link_libraries(confmap_${name} PUBLIC confmap_external)
  foreach(dep ${S_DEPENDS})
    target_link_libraries(confmap_${name} PUBLIC confmap_${dep})
  endforeach()
  set_property(GLOBAL PROPERTY CONFMAP_DEPS_${name} ${S_DEPENDS})
endfunction()

add_library(confmap INTERFACE)
foreach(stage ${CONFMAP_STAGE_ORDER})
  add_subdirectory(${stage})
  target_link_libraries(confmap INTERFACE confmap_${stage})
endforeach()

# The stages each stage may include (its DEPENDS, transitively), for the layering check.
set(allowed_file ${PROJECT_BINARY_DIR}/confmap_layering.cmake)
file(WRITE ${allowed_file} "# Generated from confmap/*/CMakeLists.txt: the stages each stage may include.\n")
foreach(stage ${CONFMAP_STAGE_ORDER})
  set(closure "")
  get_property(pending GLOBAL PROPERTY CONFMAP_DEPS_${stage})
  while(pending)
    list(POP_FRONT pending dep)
    if(NOT dep IN_LIST closure)
      list(APPEND closure ${dep})
      get_property(more GLOBAL PROPERTY CONFMAP_DEPS_${dep})
      list(APPEND pending ${more})
    endif()
  endwhile()
  file(APPEND ${allowed_file} "set(CONFMAP_ALLOWED_${stage} \"${closure}\")\n")
endforeach()
file(APPEND ${allowed_file} "set(CONFMAP_STAGES \"${CONFMAP_STAGE_ORDER}\")\n")

if(CONFMAP_BUILD_TESTS)
  add_test(NAME LayeringIncludes.EveryStageIncludesOnlyTheStagesItLinks
           COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DALLOWED=${allowed_file}
                   -P ${PROJECT_SOURCE_DIR}/cmake/check_includes.cmake)
  set_tests_properties(LayeringIncludes.EveryStageIncludesOnlyTheStagesItLinks PROPERTIES LABELS unit)
  # Controls: the check on tests/layering_violation, a tree that breaks each rule once, must report
  # that break with its file and line.
  function(confmap_layering_control name expected)
    add_test(NAME LayeringIncludes.${name}
             COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}/tests/layering_violation
                     -DALLOWED=${allowed_file} -P ${PROJECT_SOURCE_DIR}/cmake/check_includes.cmake)
    set_tests_properties(LayeringIncludes.${name} PROPERTIES PASS_REGULAR_EXPRESSION "${expected}" LABELS unit)
  endfunction()
  confmap_layering_control(AnUpwardIncludeIsReportedWithItsLine
                           "confmap/map/layer.h:4: stage 'map' includes stage 'pipeline'")
  confmap_layering_control(AnotherStagesInternalHeaderIsReported
                           "confmap/mesh/reach_in.h:5: stage 'mesh' includes an internal header of stage 'tsdf'")
  confmap_layering_control(AShellIncludingAnInternalHeaderIsReported
                           "apps/rectify_by_hand.cc:3: a shell includes an internal header of stage 'tsdf'")
  confmap_layering_control(AShellThatRectifiesByItselfIsReported
                           "apps/rectify_by_hand.cc:6: rectifies by itself \\(StereoRectifier\\)")
endif()
