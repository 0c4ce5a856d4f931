// A progress line for long runs on stderr: rewritten in place on a terminal, one line every few
// seconds otherwise (logs, CI), so a user always sees frames done and frames per second.
#pragma once

#include <cstddef>
#include <string>

#include "confmap/core/timer.h"

namespace confmap {

class ProgressLine {
 public:
  ProgressLine(std::string label, std::size_t total);
  ~ProgressLine();
  // `detail` is appended to the line (e.g. current stage times).
  void Update(std::size_t done, const std::string& detail = "");
  void Finish();

 private:
  std::string label_;
  std::size_t total_;
  bool tty_;
  bool finished_ = false;
  Timer timer_;
  double last_print_ = -1e9;
};

}  // namespace confmap
