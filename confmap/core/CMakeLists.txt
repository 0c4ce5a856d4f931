target_sources(confmap PRIVATE camera.cc parallel.cc progress.cc timer.cc options.cc)
confmap_add_test(core_test options_test.cc parallel_test.cc)
