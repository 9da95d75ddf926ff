#include "mdbc_steps.cuh"

#include "kernels/mdbc_math.hpp"

namespace ngrid::cuda {
namespace {

constexpr unsigned kMdbcThreads = 128;

// The candidates of point q, visited in the order the CPU visits them.
struct VisitExact {
  ExactCandidates c;
  bool fluidOnly;
  template <class Visit>
  NGRID_HD void operator()(const Vec4& q, Visit&& visit) const {
    forEachExactNeighbour(c.spec, c.entries, c.binStart, q, fluidOnly, visit);
  }
};
struct VisitUniform {
  UniformCandidates c;
  template <class Visit>
  NGRID_HD void operator()(const Vec4& q, Visit&& visit) const {
    forEachUniformNeighbour(c.grid, c.cellStarts, c.cellStarts + 1, q,
                            [&](std::uint32_t n) { visit(std::size_t(n)); });
  }
};

template <class Neighbours>
__global__ void mdbcKernel(StateView s, std::size_t n, const Vec4* ghosts, SphParams p, Neighbours nb) {
  const std::size_t c = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (c < n) mdbcCell(s, c, ghosts, p, nb);
}

template <class Neighbours>
__global__ void noPenKernel(ConstStateView s, std::size_t c0, std::size_t c1, const Vec4* ghosts, SphParams p,
                            Neighbours nb, Vec4* out) {
  const std::size_t c = c0 + std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (c < c1) out[c] = noPenetrationShift(s, c, ghosts, p, nb);
}

}  // namespace

// The exact grid's boundary particles look for fluid only (as the CPU's prepareSearch).
void mdbcDensities(StateView s, std::size_t n, const Vec4* ghosts, const SphParams& p, const ExactCandidates& c,
                   cudaStream_t st) {
  if (n == 0) return;
  mdbcKernel<<<blocksFor(n, kMdbcThreads), kMdbcThreads, 0, st>>>(s, n, ghosts, p, VisitExact{c, true});
  NGRID_CUDA_CHECK_LAUNCH("mdbcKernel (exact grid)");
}
void mdbcDensities(StateView s, std::size_t n, const Vec4* ghosts, const SphParams& p, const UniformCandidates& c,
                   cudaStream_t st) {
  if (n == 0) return;
  mdbcKernel<<<blocksFor(n, kMdbcThreads), kMdbcThreads, 0, st>>>(s, n, ghosts, p, VisitUniform{c});
  NGRID_CUDA_CHECK_LAUNCH("mdbcKernel (comparator)");
}

// A fluid particle's candidates of every kind (its boundary neighbours are what count).
void noPenetrationShifts(ConstStateView s, std::size_t c0, std::size_t c1, const Vec4* ghosts, const SphParams& p,
                         const ExactCandidates& c, Vec4* out, cudaStream_t st) {
  if (c1 <= c0) return;
  noPenKernel<<<blocksFor(c1 - c0, kMdbcThreads), kMdbcThreads, 0, st>>>(s, c0, c1, ghosts, p, VisitExact{c, false},
                                                                         out);
  NGRID_CUDA_CHECK_LAUNCH("noPenKernel (exact grid)");
}
void noPenetrationShifts(ConstStateView s, std::size_t c0, std::size_t c1, const Vec4* ghosts, const SphParams& p,
                         const UniformCandidates& c, Vec4* out, cudaStream_t st) {
  if (c1 <= c0) return;
  noPenKernel<<<blocksFor(c1 - c0, kMdbcThreads), kMdbcThreads, 0, st>>>(s, c0, c1, ghosts, p, VisitUniform{c}, out);
  NGRID_CUDA_CHECK_LAUNCH("noPenKernel (comparator)");
}

void DeviceGhosts::set(const std::vector<Vec4>& ghosts, cudaStream_t st) {
  count_ = ghosts.size();
  if (ghosts_.size() < count_) ghosts_.allocate(count_, "mDBC's ghost nodes");
  if (count_ == 0) return;
  NGRID_CUDA_CHECK(cudaMemcpyAsync(ghosts_.get(), ghosts.data(), count_ * sizeof(Vec4), cudaMemcpyHostToDevice, st));
  NGRID_CUDA_CHECK(cudaStreamSynchronize(st));
}

Vec4* DeviceGhosts::shifts(std::size_t n) {
  if (shifts_.size() < n) shifts_.allocate(n, "mDBC's penetration shifts");
  return shifts_.get();
}

}  // namespace ngrid::cuda
