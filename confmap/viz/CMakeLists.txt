target_sources(confmap PRIVATE map_render.cc esdf_slice.cc)
confmap_add_test(viz_test colormap_test.cc map_render_test.cc esdf_slice_test.cc)
