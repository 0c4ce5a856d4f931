confmap_add_stage(plan SOURCES path_planner.cc DEPENDS core map esdf)
confmap_add_test(plan_test path_planner_test.cc)
