// Internal to the RAFT-Stereo backend (the raft_*.cc files that see libtorch); no other module
// includes this header. Owns: the state-dict type shared by the checkpoint reader and the network.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <ATen/core/Tensor.h>

namespace confmap::raft {

// Tensors by name in the checkpoint's order, the DataParallel prefix `module.` removed.
using StateDict = std::vector<std::pair<std::string, at::Tensor>>;

// Reads a PyTorch zip checkpoint whose pickle is a state dict: an OrderedDict (or dict) of tensors
// saved by torch.save, as the official training script writes them. Throws confmap::Error naming
// the file and what was unexpected (another pickle shape, an unsupported global or dtype, a missing
// or short storage record).
StateDict LoadCheckpoint(const std::string& path);

}  // namespace confmap::raft
