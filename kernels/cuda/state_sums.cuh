// An output's diagnostics summed on the card (kernels/state_sums.hpp): a block of 256 threads a
// chunk of cells, each thread its cells in order, a fixed tree over the threads, the blocks' partial
// sums added on the host in block order; so the same state gives the same sums at every call, and
// only a few kilobytes leave the card. Included by .cu files.
#pragma once
#include <cuda_runtime.h>

#include <cstddef>
#include <vector>

#include "device_support.cuh"
#include "kernels/state_sums.hpp"

namespace ngrid::cuda {

class StateSumsGpu {
 public:
  // Over cells [c0, c1) of s; synchronises (the partial sums come back).
  StateSums run(ConstStateView s, std::size_t c0, std::size_t c1, const WallPlanes& walls, const SphParams& p,
                cudaStream_t st);
  std::size_t deviceBytes() const { return partial_.bytes(); }

 private:
  DeviceArray<StateSums> partial_;
  std::vector<StateSums> host_;
};

}  // namespace ngrid::cuda
