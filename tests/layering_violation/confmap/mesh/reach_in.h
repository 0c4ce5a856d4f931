// A deliberate layering violation, for the LayeringIncludes control test only: mesh may include
// tsdf, but not its internal headers.
#pragma once

#include "confmap/tsdf/internal/frame_geometry.h"
