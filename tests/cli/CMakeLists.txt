confmap_add_test(cli_test LABEL e2e eval_stereo_suite_cli_test.cc errors_doc_test.cc fuse_depth_cli_test.cc run_cli_test.cc
                 simulate_cli_test.cc)
if(CONFMAP_BUILD_TESTS)
  add_dependencies(cli_test confmap_cli)
  # errors_doc_test.cc reads docs/errors.md from the source tree.
  target_compile_definitions(cli_test PRIVATE CONFMAP_CLI_PATH="$<TARGET_FILE:confmap_cli>"
                                              CONFMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
