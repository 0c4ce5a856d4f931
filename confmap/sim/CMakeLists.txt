target_sources(confmap PRIVATE scene.cc)
confmap_add_test(sim_test scene_test.cc)
