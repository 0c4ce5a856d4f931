# One static library per stage of the data flow, each linked only to the stages below it; the
# DEPENDS lists are the layering (docs/architecture.md draws it), and the LayeringIncludes test
# fails on any #include of a stage a library does not depend on. `confmap` is the umbrella that the
# apps, tests and benchmarks link.
add_library(confmap_external INTERFACE)
target_include_directories(confmap_external INTERFACE ${PROJECT_SOURCE_DIR})
target_include_directories(confmap_external SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(confmap_external INTERFACE Eigen3::Eigen ${OpenCV_LIBS} yaml-cpp spdlog::spdlog
                      nlohmann_json::nlohmann_json Threads::Threads)

set(CONFMAP_STAGE_ORDER core map tsdf mesh esdf stereo io eval viz sim pipeline)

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
  # Control: a tree with one upward include must fail, naming the file, line and stages.
  add_test(NAME LayeringIncludes.AnUpwardIncludeIsReportedWithItsLine
           COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}/tests/layering_violation
                   -DALLOWED=${allowed_file} -P ${PROJECT_SOURCE_DIR}/cmake/check_includes.cmake)
  set_tests_properties(LayeringIncludes.AnUpwardIncludeIsReportedWithItsLine PROPERTIES
                       PASS_REGULAR_EXPRESSION "confmap/map/layer.h:4: stage 'map' includes stage 'pipeline'")
  # Control: the same tree also reaches into another stage's internal/ folder.
  add_test(NAME LayeringIncludes.AnotherStagesInternalHeaderIsReported
           COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}/tests/layering_violation
                   -DALLOWED=${allowed_file} -P ${PROJECT_SOURCE_DIR}/cmake/check_includes.cmake)
  set_tests_properties(LayeringIncludes.AnotherStagesInternalHeaderIsReported PROPERTIES
                       PASS_REGULAR_EXPRESSION "confmap/mesh/reach_in.h:5: stage 'mesh' includes an internal header of stage 'tsdf'")
  # Controls: the same tree has a shell that reaches into internal/ and rectifies by itself.
  add_test(NAME LayeringIncludes.AShellIncludingAnInternalHeaderIsReported
           COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}/tests/layering_violation
                   -DALLOWED=${allowed_file} -P ${PROJECT_SOURCE_DIR}/cmake/check_includes.cmake)
  set_tests_properties(LayeringIncludes.AShellIncludingAnInternalHeaderIsReported PROPERTIES
                       PASS_REGULAR_EXPRESSION "apps/rectify_by_hand.cc:3: a shell includes an internal header of stage 'tsdf'")
  add_test(NAME LayeringIncludes.AShellThatRectifiesByItselfIsReported
           COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}/tests/layering_violation
                   -DALLOWED=${allowed_file} -P ${PROJECT_SOURCE_DIR}/cmake/check_includes.cmake)
  set_tests_properties(LayeringIncludes.AShellThatRectifiesByItselfIsReported PROPERTIES
                       PASS_REGULAR_EXPRESSION "apps/rectify_by_hand.cc:6: rectifies by itself \\(StereoRectifier\\)")
  set_tests_properties(LayeringIncludes.EveryStageIncludesOnlyTheStagesItLinks
                       LayeringIncludes.AnUpwardIncludeIsReportedWithItsLine
                       LayeringIncludes.AnotherStagesInternalHeaderIsReported
                       LayeringIncludes.AShellIncludingAnInternalHeaderIsReported
                       LayeringIncludes.AShellThatRectifiesByItselfIsReported PROPERTIES LABELS unit)
endif()
