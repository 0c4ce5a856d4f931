confmap_add_stage(esdf SOURCES esdf_integrator.cc esdf_query.cc DEPENDS core map tsdf)
confmap_add_test(esdf_test esdf_integrator_test.cc esdf_query_test.cc)
