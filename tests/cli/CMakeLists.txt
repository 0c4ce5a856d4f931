confmap_add_test(cli_test LABEL e2e eval_stereo_suite_cli_test.cc errors_doc_test.cc fuse_depth_cli_test.cc run_cli_test.cc
                 simulate_cli_test.cc)
if(CONFMAP_BUILD_TESTS)
  add_dependencies(cli_test confmap_cli)
  # errors_doc_test.cc reads docs/errors.md from the source tree.
  target_compile_definitions(cli_test PRIVATE CONFMAP_CLI_PATH="$<TARGET_FILE:confmap_cli>"
                                              CONFMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# The browser viewer in headless Chromium (label `browser`): only where this build has the viewer
# (confmap/viz/CMakeLists.txt) and Chromium is installed (scripts/install-deps.sh installs both).
find_program(CONFMAP_CHROMIUM NAMES chromium chromium-browser)
if(CONFMAP_BUILD_TESTS AND CONFMAP_VIEWER AND CONFMAP_CHROMIUM AND CONFMAP_NODE)
  add_test(NAME Viewer.HeadlessChromiumDrawsThresholdsAndPicksA30FrameRun
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/view_browser_test.sh $<TARGET_FILE:confmap_cli>
                   ${PROJECT_SOURCE_DIR}/confmap/viz/web ${CMAKE_CURRENT_BINARY_DIR}/view_browser)
  set_tests_properties(Viewer.HeadlessChromiumDrawsThresholdsAndPicksA30FrameRun PROPERTIES
                       LABELS browser TIMEOUT 600 ENVIRONMENT "CHROMIUM=${CONFMAP_CHROMIUM}")
elseif(CONFMAP_BUILD_TESTS)
  message(STATUS "viewer: no browser test (needs the viewer, Node.js and Chromium; scripts/install-deps.sh)")
endif()
