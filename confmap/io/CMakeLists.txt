confmap_add_stage(io SOURCES euroc.cc gltf.cc ply.cc tum.cc map_file.cc DEPENDS core stereo map tsdf esdf)
target_link_libraries(confmap_io PRIVATE ZLIB::ZLIB)  # CRC-32 of the map file
confmap_add_test(io_test gltf_test.cc ply_test.cc tum_test.cc euroc_test.cc map_file_test.cc)
confmap_add_fuzz(map_file_fuzz map_file_fuzz.cc)
confmap_add_fuzz(ply_fuzz ply_fuzz.cc)
confmap_add_fuzz(tum_fuzz tum_fuzz.cc)
confmap_add_fuzz(euroc_fuzz euroc_fuzz.cc)
