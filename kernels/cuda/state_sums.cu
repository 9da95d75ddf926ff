#include "state_sums.cuh"

#include <stdexcept>
#include <string>

namespace ngrid::cuda {
namespace {

constexpr unsigned kSumThreads = 256;
// Cells a block sums: a constant, so that the sums do not depend on the device.
constexpr std::size_t kSumChunk = std::size_t(kSumThreads) * 64;

__global__ void __launch_bounds__(kSumThreads) stateSumsKernel(ConstStateView s, std::size_t c0, std::size_t c1,
                                                               WallPlanes walls, SphParams p, StateSums* partial) {
  // Raw bytes: a __shared__ array may not have a constructor run.
  __shared__ alignas(StateSums) unsigned char bytes[sizeof(StateSums) * kSumThreads];
  StateSums* part = reinterpret_cast<StateSums*>(bytes);
  const std::size_t begin = c0 + std::size_t(blockIdx.x) * kSumChunk;
  const std::size_t end = begin + kSumChunk < c1 ? begin + kSumChunk : c1;
  StateSums mine;
  for (std::size_t c = begin + threadIdx.x; c < end; c += kSumThreads)
    addParticle(mine, s.posp[c], s.veld[c], s.id[c], p, walls);
  part[threadIdx.x] = mine;
  __syncthreads();
  for (unsigned h = kSumThreads / 2; h > 0; h >>= 1) {
    if (threadIdx.x < h) part[threadIdx.x].add(part[threadIdx.x + h]);
    __syncthreads();
  }
  if (threadIdx.x == 0) partial[blockIdx.x] = part[0];
}

}  // namespace

StateSums StateSumsGpu::run(ConstStateView s, std::size_t c0, std::size_t c1, const WallPlanes& walls,
                            const SphParams& p, cudaStream_t st) {
  StateSums total;
  if (c1 <= c0) return total;
  const std::size_t blocks = (c1 - c0 + kSumChunk - 1) / kSumChunk;
  if (blocks > 0x7fffffffu)
    throw std::invalid_argument("CUDA backend: the diagnostics over " + std::to_string(c1 - c0) +
                                " cells exceed one launch");
  if (partial_.size() < blocks) partial_.allocate(blocks, "diagnostics partial sums");
  stateSumsKernel<<<unsigned(blocks), kSumThreads, 0, st>>>(s, c0, c1, walls, p, partial_.get());
  NGRID_CUDA_CHECK_LAUNCH("stateSumsKernel");
  host_.resize(blocks);
  NGRID_CUDA_CHECK(cudaMemcpyAsync(host_.data(), partial_.get(), blocks * sizeof(StateSums), cudaMemcpyDeviceToHost, st));
  NGRID_CUDA_CHECK(cudaStreamSynchronize(st));
  for (const StateSums& b : host_) total.add(b);
  return total;
}

}  // namespace ngrid::cuda
