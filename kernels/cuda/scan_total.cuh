// An exclusive scan of n counts on the stream into out (out[n - 1] the sum of the first n - 1: the
// callers pass their count of items plus one, whose last count is 0) and its total read back; syncs.
// Included by .cu files.
#pragma once
#include <cub/device/device_scan.cuh>
#include <cuda_runtime.h>

#include <cstddef>

#include "device_support.cuh"

namespace ngrid::cuda {

template <class T>
T scanWithTotal(DeviceArray<unsigned char>& temp, const T* in, T* out, std::size_t n, cudaStream_t st) {
  std::size_t bytes = temp.size();
  NGRID_CUDA_CHECK(cub::DeviceScan::ExclusiveSum(temp.get(), bytes, in, out, int(n), st));
  T total{};
  NGRID_CUDA_CHECK(cudaMemcpyAsync(&total, out + (n - 1), sizeof total, cudaMemcpyDeviceToHost, st));
  NGRID_CUDA_CHECK(cudaStreamSynchronize(st));
  return total;
}

}  // namespace ngrid::cuda
