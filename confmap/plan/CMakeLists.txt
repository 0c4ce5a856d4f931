confmap_add_stage(plan SOURCES confidence_model.cc inspection.cc path_planner.cc view_planner.cc viewed_space.cc
                  DEPENDS core map tsdf esdf)
confmap_add_test(plan_test confidence_model_test.cc path_planner_test.cc view_planner_test.cc)
