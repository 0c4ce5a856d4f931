// A deliberate layering violation, for the LayeringIncludes control test only.
#pragma once

#include "confmap/pipeline/mapper.h"
