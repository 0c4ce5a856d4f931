confmap_add_stage(core SOURCES camera.cc parallel.cc progress.cc timer.cc options.cc atomic_file.cc npy.cc)
confmap_add_test(core_test options_test.cc parallel_test.cc colormap_test.cc npy_test.cc atomic_file_test.cc)
confmap_add_fuzz(npy_fuzz npy_fuzz.cc)
