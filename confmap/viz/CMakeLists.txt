confmap_add_test(viz_test colormap_test.cc)
