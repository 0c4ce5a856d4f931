// The browser viewer's script (confmap/viz/web: three.js and the viewer, bundled by build.mjs at
// build time) as text to embed in view.html. A build without Node.js or the npm packages has none.
#pragma once

#include <string>

namespace confmap {

// The script in pieces ending with nullptr (the generated viewer_script.cc); only nullptr when
// this build has no viewer.
extern const char* const kViewerScriptPieces[];

// The whole script, or "" when this build has no viewer.
std::string ViewerScript();

// False when this build has no viewer: view.html cannot be written.
bool ViewerAvailable();

// Why a build has no viewer, for the one line the CLI prints.
inline constexpr const char* kNoViewerReason =
    "this build has no browser viewer: Node.js or the npm packages in confmap/viz/web/node_modules were missing "
    "when it was configured (scripts/install-deps.sh installs them; then re-run cmake)";

}  // namespace confmap
