confmap_add_stage(plan SOURCES path_planner.cc view_planner.cc viewed_space.cc DEPENDS core map tsdf esdf)
confmap_add_test(plan_test path_planner_test.cc view_planner_test.cc)
