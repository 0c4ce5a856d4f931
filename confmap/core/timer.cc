#include "confmap/core/timer.h"

#include <sys/resource.h>

namespace confmap {

double PeakRssMb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;  // Linux reports KiB
}

}  // namespace confmap
