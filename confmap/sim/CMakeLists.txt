confmap_add_stage(sim SOURCES scene.cc heightfield.cc material.cc render.cc worlds.cc trajectory.cc simulator.cc dataset.cc depth_sensor.cc visibility.cc DEPENDS core io)
confmap_add_test(sim_test depth_sensor_test.cc scene_test.cc heightfield_test.cc render_test.cc trajectory_test.cc dataset_test.cc visibility_test.cc)
