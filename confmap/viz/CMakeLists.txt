# The viewer script (web/src and three.js) is bundled into a generated source at build time by
# Node.js with the npm packages scripts/install-deps.sh installs; without them the library has an
# empty script, view.html is not written and the CLI says why.
# The bundle and the empty script are two files, so that a build configured before `npm ci` and
# configured again after it bundles: with one file, the empty script written at the first
# configuration was newer than the sources the bundle depends on, and the bundle never ran.
set(web ${CMAKE_CURRENT_SOURCE_DIR}/web)
find_program(CONFMAP_NODE node)
if(CONFMAP_NODE AND EXISTS ${web}/node_modules/three/package.json AND EXISTS ${web}/node_modules/esbuild/package.json)
  set(viewer_cc ${CMAKE_CURRENT_BINARY_DIR}/viewer_script_bundle.cc)
  file(GLOB viewer_sources CONFIGURE_DEPENDS ${web}/src/*.js)
  # npm's own record of what it installed: a later `npm ci` of other packages bundles again.
  set(installed ${web}/node_modules/.package-lock.json)
  if(NOT EXISTS ${installed})
    set(installed "")
  endif()
  add_custom_command(OUTPUT ${viewer_cc} COMMAND ${CONFMAP_NODE} ${web}/build.mjs ${viewer_cc}
                     DEPENDS ${viewer_sources} ${web}/build.mjs ${web}/package-lock.json ${installed}
                     COMMENT "Bundling the browser viewer (three.js and confmap/viz/web/src)" VERBATIM)
  set(CONFMAP_VIEWER ON CACHE INTERNAL "view.html can be written")
else()
  message(STATUS "viewer: no Node.js or no npm packages in confmap/viz/web/node_modules (scripts/install-deps.sh "
                 "installs them): this build writes no view.html")
  set(viewer_cc ${CMAKE_CURRENT_BINARY_DIR}/viewer_script_none.cc)
  file(WRITE ${viewer_cc} "// No viewer in this build (see confmap/viz/CMakeLists.txt).\n"
                          "#include \"confmap/viz/viewer_script.h\"\n"
                          "namespace confmap {\nconst char* const kViewerScriptPieces[] = {nullptr};\n}\n")
  set(CONFMAP_VIEWER OFF CACHE INTERNAL "view.html can be written")
endif()

confmap_add_stage(viz SOURCES map_render.cc esdf_slice.cc plots.cc stereo_pictures.cc view_page.cc viewer_script_text.cc
                  ${viewer_cc}
                  DEPENDS core esdf)
confmap_add_test(viz_test map_render_test.cc esdf_slice_test.cc plots_test.cc view_page_test.cc)
