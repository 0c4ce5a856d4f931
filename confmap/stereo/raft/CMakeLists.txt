# RAFT-Stereo. libtorch is confined to confmap_raft (raft_checkpoint.cc, raft_network.cc); the rest of
# confmap sees only raft_matcher.h. confmap_raft and confmap_stereo link each other (static libraries).
target_sources(confmap_stereo PRIVATE raft_options.cc)
if(CONFMAP_WITH_TORCH)
  add_library(confmap_raft STATIC raft_checkpoint.cc raft_network.cc)
  target_link_libraries(confmap_raft PRIVATE confmap_stereo torch)
  target_link_libraries(confmap_stereo PRIVATE confmap_raft)
else()
  target_sources(confmap_stereo PRIVATE raft_unavailable.cc)
endif()
confmap_add_test(raft_test raft_test.cc)
if(TARGET raft_test)
  target_compile_definitions(raft_test PRIVATE CONFMAP_RAFT_REFERENCE_DIR="${CONFMAP_RAFT_REFERENCE_DIR}")
endif()
