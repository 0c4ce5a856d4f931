// Wall-clock timing and peak resident memory, for the timings every command reports.
#pragma once

#include <chrono>

namespace confmap {

class Timer {
 public:
  Timer() : start_(std::chrono::steady_clock::now()) {}
  double Seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  void Reset() { start_ = std::chrono::steady_clock::now(); }

 private:
  std::chrono::steady_clock::time_point start_;
};

// Peak resident set size of this process in MiB (getrusage).
double PeakRssMb();

}  // namespace confmap
