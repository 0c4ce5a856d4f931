#include "confmap/core/progress.h"

#include <unistd.h>

#include <cstdio>

namespace confmap {

ProgressLine::ProgressLine(std::string label, std::size_t total)
    : label_(std::move(label)), total_(total), tty_(::isatty(STDERR_FILENO) != 0) {}

ProgressLine::~ProgressLine() {
  if (tty_ && !finished_ && last_print_ > -1e9) std::fputc('\n', stderr);
}

void ProgressLine::Update(std::size_t done, const std::string& detail) {
  const double now = timer_.Seconds();
  const bool last = done >= total_;
  if (!last && now - last_print_ < (tty_ ? 0.2 : 5.0)) return;
  last_print_ = now;
  const double rate = now > 0 ? done / now : 0.0;
  std::fprintf(stderr, "%s%s %zu/%zu frames, %.1f frames/s%s%s%s", tty_ ? "\r\033[K" : "", label_.c_str(), done, total_,
               rate, detail.empty() ? "" : ", ", detail.c_str(), tty_ ? "" : "\n");
  std::fflush(stderr);
}

void ProgressLine::Finish() {
  if (tty_ && !finished_ && last_print_ > -1e9) std::fputc('\n', stderr);
  finished_ = true;
}

}  // namespace confmap
