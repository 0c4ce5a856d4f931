confmap_add_stage(viz SOURCES map_render.cc esdf_slice.cc DEPENDS core esdf)
confmap_add_test(viz_test map_render_test.cc esdf_slice_test.cc)
