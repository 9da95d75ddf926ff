// The comparator on the GPU: particles sorted by uniform cell (stable CUB radix sort of cell
// indices, so the order is the CPU counting sort's), cell start/end, and the 27-cell search of
// uniform_gather.hpp.
#pragma once
#include <cuda_runtime.h>

#include "device_support.cuh"
#include "kernels/uniform_gather.hpp"

namespace ngrid::cuda {

class UniformSearch {
 public:
  void setGrid(const UniformGridSpec& u);
  // Scratch for n particles: cell keys and source indices (double-buffered) and CUB's temporary storage.
  void reserve(std::size_t n);
  // Sorts src by cell into dst (the Verlet memory too where both have one) and fills cell start/end.
  void build(ConstStateView src, StateView dst, std::size_t n, cudaStream_t s);
  void density(ConstStateView src, StateView dst, std::size_t n, const SphParams& p, cudaStream_t s);
  void forces(ConstStateView src, StateView dst, std::size_t n, const SphParams& p, BadFlags* bad, int call,
              cudaStream_t s);
  // WCSPH: the interaction of the n sorted particles of src into res, the maxima into `maxima`.
  void interact(ConstStateView src, Vec4* res, std::size_t n, const SphParams& p, unsigned* maxima, cudaStream_t s);
  std::size_t deviceBytes() const;
  const UniformGridSpec& grid() const { return u_; }
  const std::uint32_t* cellStarts() const { return startEnd_.get(); }  // of the last build: cells + 1
  static std::size_t bytesPerParticle() { return 4 * sizeof(std::uint32_t); }

 private:
  UniformGridSpec u_{};
  int bits_ = 1;
  std::size_t tempFor_ = 0;  // the temporary storage was sized for this many items and bits
  int tempBits_ = 0;
  DeviceArray<std::uint32_t> startEnd_;  // cells + 1 starts: cell c holds [start[c], start[c + 1])
  DeviceArray<std::uint32_t> keys_, keysAlt_, vals_, valsAlt_;
  DeviceArray<unsigned char> temp_;
};

}  // namespace ngrid::cuda
