# The `confmap` Python package: the compiled `_confmap` extension (translation units by topic over the
# Mapper and the stages beneath it) and the pure-Python package around it, assembled in
# build/python/confmap so that PYTHONPATH=build/python imports it.
pybind11_add_module(_confmap MODULE NO_EXTRAS src/module.cc src/convert.cc src/mapper.cc src/planner.cc src/eval_sim.cc
                    src/jobs.cc)
target_link_libraries(_confmap PRIVATE confmap)
if(CONFMAP_WITH_ROS)
  target_link_libraries(_confmap PRIVATE confmap_ros)  # run(bag=…)
endif()
set(CONFMAP_PYTHON_DIR ${CMAKE_CURRENT_BINARY_DIR})
set_target_properties(_confmap PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CONFMAP_PYTHON_DIR}/confmap)

file(GLOB CONFMAP_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/confmap/*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/confmap/*.pyi ${CMAKE_CURRENT_SOURCE_DIR}/confmap/py.typed)
foreach(file ${CONFMAP_PYTHON_FILES})
  get_filename_component(name ${file} NAME)
  configure_file(${file} ${CONFMAP_PYTHON_DIR}/confmap/${name} COPYONLY)
endforeach()

if(CONFMAP_BUILD_TESTS)
  # The pytest suite, one CTest test; the CLI binary is the reference the tests compare against.
  add_test(NAME Python.Pytest
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(Python.Pytest PROPERTIES TIMEOUT 600 LABELS python ENVIRONMENT
                       "PYTHONPATH=${CONFMAP_PYTHON_DIR};CONFMAP_CLI=$<TARGET_FILE:confmap_cli>;PYTHONDONTWRITEBYTECODE=1")

  # The examples, each on a few small frames, so that they keep running as the API moves.
  set(example_dir ${PROJECT_SOURCE_DIR}/examples/python)
  set(example_out ${CMAKE_CURRENT_BINARY_DIR}/example_out)
  set(small --frames 8 --width 240 --height 180)
  add_test(NAME Python.Example.MapSimulatedLap
           COMMAND ${Python_EXECUTABLE} ${example_dir}/map_simulated_lap.py ${small} --out ${example_out}/lap)
  add_test(NAME Python.Example.FuseNetworkDepth COMMAND ${Python_EXECUTABLE} ${example_dir}/fuse_network_depth.py ${small})
  add_test(NAME Python.Example.EsdfPath
           COMMAND ${Python_EXECUTABLE} ${example_dir}/esdf_path.py ${small} --plot ${example_out}/esdf_path.png)
  set_tests_properties(Python.Example.MapSimulatedLap Python.Example.FuseNetworkDepth Python.Example.EsdfPath
                       PROPERTIES TIMEOUT 300 LABELS python
                       ENVIRONMENT "PYTHONPATH=${CONFMAP_PYTHON_DIR};PYTHONDONTWRITEBYTECODE=1")
  # On the real pairs: skipped (exit 77) with the reason when the real-data folder is absent. The
  # folder is CONFMAP_REAL_DATA_DIR from the environment when set, as for the C++ tests.
  add_test(NAME Python.Example.RealSubpixelLocking
           COMMAND sh -c "dir=\${CONFMAP_REAL_DATA_DIR:-$1}; test -f \"$dir/stereo/pairs.tsv\" || { echo \"real data not present: $dir/stereo/pairs.tsv\"; exit 77; }; exec \"$0\" \"$2\" --manifest \"$dir/stereo/pairs.tsv\" --limit 3"
                   ${Python_EXECUTABLE} ${CONFMAP_REAL_DATA_DIR} ${example_dir}/subpixel_locking.py)
  set_tests_properties(Python.Example.RealSubpixelLocking PROPERTIES TIMEOUT 300 LABELS real SKIP_RETURN_CODE 77
                       ENVIRONMENT "PYTHONPATH=${CONFMAP_PYTHON_DIR};PYTHONDONTWRITEBYTECODE=1")
endif()
