#include "wcsph_steps.cuh"

#include <cstring>
#include <stdexcept>
#include <string>

#include "kernels/wcsph_cell.hpp"

namespace ngrid::cuda {
namespace {

constexpr unsigned kIntegrateThreads = 256;
constexpr unsigned kProbeThreads = 256;
// Cells a probe block sums: a constant, so that the sums do not depend on the device.
constexpr std::size_t kProbeChunk = std::size_t(kProbeThreads) * 32;

__global__ void integrateKernel(StateView s, const Vec4* res, std::size_t c0, std::size_t c1, VerletStep step,
                                SphParams p, BadFlags* bad, int call, const Vec4* noPen) {
  const std::size_t c = c0 + std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (c < c1 && !integrateCell(s, res, c, step, p, noPen)) markBad(bad, call, (long long)c);
}

__global__ void symplecticKernel(StateView s, const Vec4* res, std::size_t c0, std::size_t c1, SymplecticStage stage,
                                 SphParams p, BadFlags* bad, int call, const Vec4* noPen) {
  const std::size_t c = c0 + std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (c < c1 && !symplecticCell(s, res, c, stage, p, noPen)) markBad(bad, call, (long long)c);
}

// Block (chunk b, probe q): the sums of probe q over cells [c0 + b kProbeChunk, ...), each thread's
// cells in order, then a fixed tree over the threads.
__global__ void probeKernel(ConstStateView s, std::size_t c0, std::size_t c1, const ProbePoint* probes, SphParams p,
                            double* partial) {
  __shared__ double s0[kProbeThreads], s1[kProbeThreads];
  const ProbePoint pr = probes[blockIdx.y];
  const std::size_t begin = c0 + std::size_t(blockIdx.x) * kProbeChunk;
  const std::size_t end = begin + kProbeChunk < c1 ? begin + kProbeChunk : c1;
  double a = 0, b = 0;
  for (std::size_t c = begin + threadIdx.x; c < end; c += kProbeThreads) addToProbe(pr, s.posp[c], s.veld[c], s.id[c], p, a, b);
  s0[threadIdx.x] = a;
  s1[threadIdx.x] = b;
  __syncthreads();
  for (unsigned h = kProbeThreads / 2; h > 0; h >>= 1) {
    if (threadIdx.x < h) {
      s0[threadIdx.x] += s0[threadIdx.x + h];
      s1[threadIdx.x] += s1[threadIdx.x + h];
    }
    __syncthreads();
  }
  if (threadIdx.x == 0) {
    double* out = partial + 2 * (std::size_t(blockIdx.y) * gridDim.x + blockIdx.x);
    out[0] = s0[0];
    out[1] = s1[0];
  }
}

}  // namespace

void DeviceMaxima::FreeHost::operator()(unsigned* p) const noexcept { cudaFreeHost(p); }

void DeviceMaxima::allocate() {
  d_.allocate(3, "the time step's maxima");
  unsigned* h = nullptr;
  NGRID_CUDA_CHECK(cudaMallocHost(&h, 3 * sizeof(unsigned)));
  host_.reset(h);
}

void DeviceMaxima::reset(cudaStream_t s) { NGRID_CUDA_CHECK(cudaMemsetAsync(d_.get(), 0, d_.bytes(), s)); }

StepMaxima DeviceMaxima::take(cudaStream_t s) {
  NGRID_CUDA_CHECK(cudaMemcpyAsync(host_.get(), d_.get(), d_.bytes(), cudaMemcpyDeviceToHost, s));
  reset(s);
  NGRID_CUDA_CHECK(cudaStreamSynchronize(s));
  StepMaxima m;
  std::memcpy(&m.aceMax2, host_.get(), sizeof(float));
  std::memcpy(&m.viscMax, host_.get() + 1, sizeof(float));
  std::memcpy(&m.velMax2, host_.get() + 2, sizeof(float));
  return m;
}

void integrateCells(StateView s, const Vec4* res, std::size_t c0, std::size_t c1, const VerletStep& step,
                    const SphParams& p, BadFlags* bad, int call, cudaStream_t st, const Vec4* noPen) {
  if (c1 <= c0) return;
  integrateKernel<<<blocksFor(c1 - c0, kIntegrateThreads), kIntegrateThreads, 0, st>>>(s, res, c0, c1, step, p, bad,
                                                                                      call, noPen);
  NGRID_CUDA_CHECK_LAUNCH("integrateKernel");
}

void integrateSymplecticCells(StateView s, const Vec4* res, std::size_t c0, std::size_t c1,
                              const SymplecticStage& stage, const SphParams& p, BadFlags* bad, int call,
                              cudaStream_t st, const Vec4* noPen) {
  if (c1 <= c0) return;
  symplecticKernel<<<blocksFor(c1 - c0, kIntegrateThreads), kIntegrateThreads, 0, st>>>(s, res, c0, c1, stage, p,
                                                                                       bad, call, noPen);
  NGRID_CUDA_CHECK_LAUNCH("symplecticKernel");
}

std::vector<double> ProbeSums::run(ConstStateView s, std::size_t c0, std::size_t c1,
                                   const std::vector<ProbePoint>& probes, const SphParams& p, cudaStream_t st) {
  const std::size_t np = probes.size();
  std::vector<double> sums(2 * np, 0.0);
  if (np == 0 || c1 <= c0) return sums;
  const std::size_t chunks = (c1 - c0 + kProbeChunk - 1) / kProbeChunk;
  if (chunks > 0x7fffffffu || np > 65535)
    throw std::invalid_argument("CUDA backend: " + std::to_string(np) + " probes over " + std::to_string(c1 - c0) +
                                " cells exceed one launch");
  if (points_.size() < np) points_.allocate(np, "probe points");
  if (partial_.size() < 2 * np * chunks) partial_.allocate(2 * np * chunks, "probe partial sums");
  NGRID_CUDA_CHECK(cudaMemcpyAsync(points_.get(), probes.data(), np * sizeof(ProbePoint), cudaMemcpyHostToDevice, st));
  probeKernel<<<dim3(unsigned(chunks), unsigned(np)), kProbeThreads, 0, st>>>(s, c0, c1, points_.get(), p,
                                                                             partial_.get());
  NGRID_CUDA_CHECK_LAUNCH("probeKernel");
  host_.resize(2 * np * chunks);
  NGRID_CUDA_CHECK(cudaMemcpyAsync(host_.data(), partial_.get(), host_.size() * sizeof(double), cudaMemcpyDeviceToHost, st));
  NGRID_CUDA_CHECK(cudaStreamSynchronize(st));
  for (std::size_t q = 0; q < np; ++q)
    for (std::size_t b = 0; b < chunks; ++b) {
      sums[2 * q] += host_[2 * (q * chunks + b)];
      sums[2 * q + 1] += host_[2 * (q * chunks + b) + 1];
    }
  return sums;
}

}  // namespace ngrid::cuda
