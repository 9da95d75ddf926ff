// Error checking for every CUDA runtime call and kernel launch. Included by .cu files only.
#pragma once
#include <cuda_runtime.h>

#include <stdexcept>
#include <string>

namespace ngrid::cuda {

// A failed CUDA call: the message names the call, the file and line, and CUDA's own words.
class CudaError : public std::runtime_error {
 public:
  CudaError(cudaError_t code, const std::string& what) : std::runtime_error(what), code_(code) {}
  cudaError_t code() const { return code_; }

 private:
  cudaError_t code_;
};

[[noreturn]] void throwCudaError(cudaError_t e, const char* call, const char* file, int line);

inline void checkCuda(cudaError_t e, const char* call, const char* file, int line) {
  if (e != cudaSuccess) throwCudaError(e, call, file, line);
}

}  // namespace ngrid::cuda

// Wraps a runtime call: NGRID_CUDA_CHECK(cudaMemcpy(...)).
#define NGRID_CUDA_CHECK(call) ::ngrid::cuda::checkCuda((call), #call, __FILE__, __LINE__)
// After a kernel launch: NGRID_CUDA_CHECK_LAUNCH("sortLinesShared").
#define NGRID_CUDA_CHECK_LAUNCH(name) ::ngrid::cuda::checkCuda(cudaGetLastError(), "launch of " name, __FILE__, __LINE__)
