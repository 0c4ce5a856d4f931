// What confmap's fuzz targets share. Each reader has a *_fuzz.cc beside it that defines
// LLVMFuzzerTestOneInput; the readers' contract is that any input either reads or throws
// confmap::Error, so a target catches that and nothing else: any other exception, a crash, a
// sanitizer report or a hang is a finding. With CONFMAP_FUZZ (clang) the targets link libFuzzer;
// in every other build they link replay_main.cc and CTest replays tests/fuzz/corpus/NAME/ through them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "confmap/core/error.h"

namespace confmap::fuzzing {

// Writes the input to a file private to this process, named `name` (its suffix picks the
// reader's format), in a folder created once per process; returns its path.
std::string WriteInput(const uint8_t* data, std::size_t size, const std::string& name);

// That folder.
const std::string& ScratchDir();

// Runs `read`; a confmap::Error is the reader's way to refuse the input.
template <class F>
void Refusable(F&& read) {
  try {
    read();
  } catch (const Error&) {
  }
}

}  // namespace confmap::fuzzing

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size);
