#include "confmap/viz/viewer_script.h"

namespace confmap {

std::string ViewerScript() {
  std::string script;
  for (const char* const* piece = kViewerScriptPieces; *piece; ++piece) script += *piece;
  return script;
}

bool ViewerAvailable() { return kViewerScriptPieces[0] != nullptr; }

}  // namespace confmap
