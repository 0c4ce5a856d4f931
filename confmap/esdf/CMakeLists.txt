target_sources(confmap PRIVATE esdf_integrator.cc esdf_query.cc)
confmap_add_test(esdf_test esdf_integrator_test.cc esdf_query_test.cc)
