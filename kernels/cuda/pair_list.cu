#include <cub/device/device_scan.cuh>

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

#include "kernels/wcsph_cell.hpp"
#include "pair_list.cuh"
#include "scan_total.cuh"
#include "warp_candidates.cuh"
#include "wcsph_steps.cuh"

namespace ngrid::cuda {
namespace {

constexpr unsigned kThreads = 128;  // a multiple of 32: a warp is one group of the list
constexpr unsigned kFull = 0xffffffffu;

// Cell c's candidates, put in order (every lane of the warp calls it; none for !valid): a warp's
// search shared (warp_candidates.cuh) or each cell's own (forEachListCandidate).
template <class Put>
__device__ std::uint32_t listCandidates(bool warp, ConstStateView s, std::size_t c, bool valid, std::uint32_t nx,
                                        const ExactSearchSpec& spec, const SearchEntry* entries,
                                        const std::uint32_t* binStart, const SphParams& p, Put&& put) {
  if (warp) return warpListCandidates(s, c, valid, nx, spec, entries, binStart, p, put);
  return valid ? forEachListCandidate(s, c, spec, entries, binStart, p, put) : 0u;
}

// Each cell's count, each group's slots (32 times its longest list) and the total.
__global__ void countCandidates(ConstStateView s, std::size_t first, std::size_t cells, std::size_t groups,
                                bool warp, std::uint32_t nx, ExactSearchSpec spec,
                                const SearchEntry* entries, const std::uint32_t* binStart, SphParams p,
                                std::uint32_t* count, std::uint64_t* groupSlots, unsigned long long* total) {
  const std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  const std::uint32_t n =
      listCandidates(warp, s, first + i, i < cells, nx, spec, entries, binStart, p, [](std::uint32_t, bool) {});
  if (i < cells) count[i] = n;
  const unsigned widest = __reduce_max_sync(kFull, n);
  const unsigned sum = __reduce_add_sync(kFull, n);
  if ((threadIdx.x & 31u) == 0 && i / kListGroup < groups) {
    groupSlots[i / kListGroup] = std::uint64_t(widest) * kListGroup;
    atomicAdd(total, (unsigned long long)sum);
  }
}

// List cell i's candidates into its slots, whose number the list already holds (l.count); a cell
// that finds another number is reported (bad, with `check`). Every lane of the warp calls it.
__device__ void fillCounted(ConstStateView s, const PairListView& l, std::size_t i, bool valid, bool warp,
                            std::uint32_t nx, const ExactSearchSpec& spec, const SearchEntry* entries,
                            const std::uint32_t* binStart, const SphParams& p, std::uint32_t* slots, BadFlags* bad,
                            int check) {
  const std::size_t c = l.first + i;
  const std::uint32_t counted = valid ? l.count[i] : 0u;
  ListWriter w{counted ? slots + listSlot(l, c, 0) : nullptr, counted};
  const std::uint32_t n = listCandidates(warp, s, c, valid, nx, spec, entries, binStart, p,
                                         [&](std::uint32_t e, bool close) { w.put(e, close); });
  w.finish();
  if (valid && n != l.count[i]) markBad(bad, check, (long long)c);
}

__global__ void fillCandidates(ConstStateView s, PairListView l, std::size_t cells, bool warp, std::uint32_t nx,
                               ExactSearchSpec spec, const SearchEntry* entries, const std::uint32_t* binStart,
                               SphParams p, std::uint32_t* slots, Vec4* ref, BadFlags* bad) {
  const std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  const bool valid = i < cells;
  if (valid) ref[i] = listReference(s, l.first + i, p);
  fillCounted(s, l, i, valid, warp, nx, spec, entries, binStart, p, slots, bad, 1);
}

// The one-pass build: each group's slots from the last build's widths, with room to spare (room of
// the width, at least kOnePassSpareMin candidates a cell unless room is 0), before the search runs.
constexpr std::uint32_t kOnePassSpareMin = 8;
__global__ void onePassCapacities(const std::uint64_t* lastWidths, std::size_t groups, float room,
                                  std::uint64_t* caps) {
  const std::size_t g = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (g > groups) return;
  if (g == groups) {
    caps[g] = 0;  // the scan's total
    return;
  }
  const std::uint64_t widest = lastWidths[g] / kListGroup;
  std::uint64_t spare = std::uint64_t(ceilf(float(widest) * room));
  if (room > 0.0f && spare < kOnePassSpareMin) spare = kOnePassSpareMin;
  caps[g] = (widest + spare) * kListGroup;
}

// One search a cell: its candidates into the slots its group has (start from onePassCapacities), its
// count, the group's width for the next build and, where a cell has more candidates than its group
// has room for, *overflow (the build then moves that group and fills it again, refillOverflowing).
__global__ void fillCandidatesCapped(ConstStateView s, PairListView l, std::size_t cells, std::size_t groups,
                                     bool warp, std::uint32_t nx, ExactSearchSpec spec, const SearchEntry* entries,
                                     const std::uint32_t* binStart, SphParams p, std::uint32_t* count, std::uint32_t* slots, Vec4* ref,
                                     std::uint64_t* widths, unsigned long long* total, unsigned* overflow) {
  const std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  const bool valid = i < cells;
  const std::size_t c = l.first + i, g = i / kListGroup;
  std::uint64_t room = 0;
  if (valid) {
    ref[i] = listReference(s, c, p);
    room = (l.start[g + 1] - l.start[g]) / kListGroup;
  }
  ListWriter w{room ? slots + listSlot(l, c, 0) : nullptr, std::uint32_t(room)};
  const std::uint32_t n = listCandidates(warp, s, c, valid, nx, spec, entries, binStart, p,
                                         [&](std::uint32_t e, bool close) { w.put(e, close); });
  w.finish();
  if (valid) {
    count[i] = n;
    if (n > room) atomicOr(overflow, 1u);
  }
  const unsigned widest = __reduce_max_sync(kFull, n);
  const unsigned sum = __reduce_add_sync(kFull, n);
  if ((threadIdx.x & 31u) == 0 && i / kListGroup < groups) {
    widths[i / kListGroup] = std::uint64_t(widest) * kListGroup;
    atomicAdd(total, (unsigned long long)sum);
  }
}

// After a capped fill that overflowed: the slots a group needs beyond its room (its whole width, for
// a group whose widest cell overflowed; else 0), scanned into where the moved groups go.
__global__ void overflowSlots(const std::uint64_t* widths, const std::uint64_t* caps, std::size_t groups,
                              std::uint64_t* need) {
  const std::size_t g = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (g > groups) return;
  need[g] = g < groups && widths[g] > caps[g] ? widths[g] : 0;
}

// Moves each overflowing group's start past the slots in use (base) to its share of the scan.
__global__ void moveOverflowing(const std::uint64_t* widths, const std::uint64_t* caps, const std::uint64_t* at,
                                std::size_t groups, std::uint64_t base, std::uint64_t* start) {
  const std::size_t g = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (g < groups && widths[g] > caps[g]) start[g] = base + at[g];
}

// Fills again the groups moved by moveOverflowing (whole warps: a group is one), into their new
// slots; a cell that finds another count than the capped fill's is reported (bad).
__global__ void refillOverflowing(ConstStateView s, PairListView l, std::size_t cells, std::size_t groups,
                                  bool warp, std::uint32_t nx, ExactSearchSpec spec, const SearchEntry* entries,
                                  const std::uint32_t* binStart, SphParams p, const std::uint64_t* widths,
                                  const std::uint64_t* caps, std::uint32_t* slots, BadFlags* bad) {
  const std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  const std::size_t g = i / kListGroup;
  if (g >= groups || widths[g] <= caps[g]) return;  // the whole warp (a group is one)
  fillCounted(s, l, i, i < cells, warp, nx, spec, entries, binStart, p, slots, bad, 2);
}

// Where the prefetch walk of the list also prunes the inner list (listedInteractionCell<false, true>).
struct PruneTargets {
  std::uint32_t* slots = nullptr;  // the inner list's candidates
  std::uint32_t* count = nullptr;  // per listed cell
  Vec4* ref = nullptr;             // per listed cell, its position at the prune
  float reach2 = 0;
  unsigned long long* total = nullptr;  // the inner list's candidates, summed
};

// gpu.list_walk = "plain": the shared cell update over the list (two loops, fluid and boundary, an id
// read a neighbour); kept to measure the fused walk against.
__global__ void interactListedPlain(ConstStateView src, Vec4* res, PairListView l, std::size_t c0, std::size_t c1,
                                    SphParams p, unsigned* maxima, PruneTargets) {
  __shared__ float scratch[kMaximaScratchFloats];
  const std::size_t c = c0 + std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  StepMaxima m;
  if (c < c1) interactionCell(src, res, c, p, m, ListNeighbours{l, c});
  blockMaxima(m, scratch, maxima);
}

// gpu.list_walk = "prefetch" (the default) and "fused": listedInteractionCell, with the pair terms' options fixed at
// compile time where Kernel, Viscosity and Diffusion are not -1 (the scene's choices written into a
// local copy of the parameters, so that the compiler drops the branches on them; the same
// arithmetic, so the same bits).
// Prune: the walk of the list writes the inner list too (into pt), the listed cells [c0, c1) all of them.
template <int Kernel, int Viscosity, int Diffusion, bool SkipFar, bool Prune>
__global__ void __launch_bounds__(kThreads) interactListedFused(ConstStateView src, Vec4* res, PairListView l,
                                                                 std::size_t c0, std::size_t c1, SphParams p0,
                                                                 unsigned* maxima, PruneTargets pt) {
  __shared__ float scratch[kMaximaScratchFloats];
  SphParams p = p0;
  if (Kernel >= 0) p.kernel = Kernel;
  if (Viscosity >= 0) p.viscosityModel = Viscosity;
  if (Diffusion >= 0) p.diffusionTerm = Diffusion;
  const std::size_t c = c0 + std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  StepMaxima m;
  unsigned kept = 0;
  if (c < c1) {
    kept = listedInteractionCell<SkipFar, Prune>(src, res, l, c, p, m, PruneOut{pt.slots, pt.reach2});
    if (Prune) {
      pt.count[c - l.first] = kept;
      pt.ref[c - l.first] = listReference(src, c, p);
    }
  }
  if (Prune) {
    const unsigned sum = __reduce_add_sync(kFull, kept);
    if ((threadIdx.x & 31u) == 0 && sum) atomicAdd(pt.total, (unsigned long long)sum);
  }
  blockMaxima(m, scratch, maxima);
}

using ListedKernel = void (*)(ConstStateView, Vec4*, PairListView, std::size_t, std::size_t, SphParams, unsigned*,
                              PruneTargets);

// The fused walk for the scene's pair terms: the DualSPHysics dam break's and the default's options
// compiled in, any other combination with the options read at run time; skipFar: neighbours beyond
// the support passed over first (gpu.list_walk = "fused"), or not ("prefetch").
template <bool SkipFar, bool Prune = false>
ListedKernel fusedFor(const SphParams& p) {
  if (p.viscosityModel == kViscosityArtificial && p.diffusionTerm == kDiffusionFourtakas) {
    if (p.kernel == kKernelCubic)
      return interactListedFused<kKernelCubic, kViscosityArtificial, kDiffusionFourtakas, SkipFar, Prune>;
    if (p.kernel == kKernelWendland)
      return interactListedFused<kKernelWendland, kViscosityArtificial, kDiffusionFourtakas, SkipFar, Prune>;
  }
  return interactListedFused<-1, -1, -1, SkipFar, Prune>;
}

// worst[0]: since the build (ref), worst[1]: since the prune (innerRef, where not null). A grid-stride
// loop over a bounded number of blocks, reduced in the block: one atomic a block and value, where
// one a warp (37k warps at 1.19M cells) serialised on the two words.
constexpr unsigned kDisplacementThreads = 256, kDisplacementBlocks = 1024;
__global__ void __launch_bounds__(kDisplacementThreads) maxDisplacement(ConstStateView s, std::size_t first,
                                                                        std::size_t cells, const Vec4* ref,
                                                                        const Vec4* innerRef, SphParams p,
                                                                        unsigned* worst) {
  __shared__ unsigned warpMax[2][kDisplacementThreads / 32];
  // Non-negative floats order as their bits do (and a NaN above them all, so that it fails the rule).
  unsigned d2 = 0u, in2 = 0u;
  for (std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x; i < cells;
       i += std::size_t(gridDim.x) * blockDim.x) {
    d2 = max(d2, __float_as_uint(listDisplacement2(s, first + i, ref[i], p)));
    if (innerRef) in2 = max(in2, __float_as_uint(listDisplacement2(s, first + i, innerRef[i], p)));
  }
  const unsigned w = __reduce_max_sync(kFull, d2);
  const unsigned wi = __reduce_max_sync(kFull, in2);
  if ((threadIdx.x & 31u) == 0) {
    warpMax[0][threadIdx.x / 32] = w;
    warpMax[1][threadIdx.x / 32] = wi;
  }
  __syncthreads();
  if (threadIdx.x < 32) {
    const bool lane = threadIdx.x < kDisplacementThreads / 32;
    const unsigned bw = __reduce_max_sync(kFull, lane ? warpMax[0][threadIdx.x] : 0u);
    const unsigned bi = __reduce_max_sync(kFull, lane ? warpMax[1][threadIdx.x] : 0u);
    if (threadIdx.x == 0) {
      atomicMax(worst, bw);
      if (bi) atomicMax(worst + 1, bi);
    }
  }
}

// The inner list of the listed cells (pruneCandidates), their positions its reference; its
// candidates summed into total.
__global__ void pruneList(ConstStateView s, PairListView outer, std::size_t cells, float reach2, SphParams p,
                          std::uint32_t* innerSlots, std::uint32_t* innerCount, Vec4* innerRef,
                          unsigned long long* total) {
  const std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  unsigned n = 0;
  if (i < cells) {
    const std::size_t c = outer.first + i;
    innerRef[i] = listReference(s, c, p);
    n = pruneCandidates(s, outer, innerSlots, c, reach2);
    innerCount[i] = n;
  }
  const unsigned sum = __reduce_add_sync(kFull, n);
  if ((threadIdx.x & 31u) == 0 && sum) atomicAdd(total, (unsigned long long)sum);
}

}  // namespace

void PairListGpu::build(ConstStateView s, GridDims g, const SearchEntry* entries, const std::uint32_t* binStart,
                        const ExactSearchSpec& listSpec, int k0, int k1, const SphParams& p, cudaStream_t st) {
  requireListFits(g, "CUDA pair list");
  const std::size_t layer = std::size_t(g.nx) * std::size_t(g.ny);
  first_ = layer * std::size_t(k0);
  nx_ = std::uint32_t(g.nx);
  cells_ = layer * std::size_t(k1 - k0);
  const std::size_t groups = (cells_ + kListGroup - 1) / kListGroup;
  if (count_.size() < cells_ + kListGroup) {
    count_.allocate(cells_ + kListGroup, "pair list: counts");
    ref_.allocate(cells_ + kListGroup, "pair list: reference positions");
  }
  if (start_.size() < groups + 2) {
    start_.allocate(groups + 2, "pair list: group starts");
    widths_.allocate(groups + 2, "pair list: group slots");
    std::size_t bytes = 0;
    NGRID_CUDA_CHECK(cub::DeviceScan::ExclusiveSum(nullptr, bytes, widths_.get(), start_.get(), int(groups + 1)));
    scanTemp_.allocate(std::max<std::size_t>(bytes, 1), "pair list: scan scratch");
  }
  if (!total_.size()) {
    total_.allocate(1, "pair list: total");
    worst_.allocate(2, "pair list: displacements");
    bad_.allocate(1, "pair list: check");
  }
  const bool onePass = groups && widthsFor_ == groups && widthsFirst_ == first_;
  widthsFor_ = 0;  // until this build has written every group's width
  if (onePass) buildOnePass(s, groups, entries, binStart, listSpec, p, st);
  else buildCounted(s, groups, entries, binStart, listSpec, p, st);
  widthsFor_ = groups;  // widths_ holds this build's widths: the next build may take one pass
  widthsFirst_ = first_;
}

void PairListGpu::requireFilledAsCounted(cudaStream_t st) {
  const long long wrong = readBadCell(bad_.get(), st);
  if (wrong >= 0)
    throw std::logic_error("CUDA pair list: cell " + std::to_string(wrong) + " found other candidates than it counted");
}

void PairListGpu::buildCounted(ConstStateView s, std::size_t groups, const SearchEntry* entries,
                               const std::uint32_t* binStart, const ExactSearchSpec& listSpec, const SphParams& p,
                               cudaStream_t st) {
  NGRID_CUDA_CHECK(cudaMemsetAsync(total_.get(), 0, sizeof(unsigned long long), st));
  NGRID_CUDA_CHECK(cudaMemsetAsync(widths_.get(), 0, (groups + 1) * sizeof(std::uint64_t), st));
  const unsigned blocks = blocksFor(groups * kListGroup, kThreads);
  if (groups) {
    countCandidates<<<blocks, kThreads, 0, st>>>(s, first_, cells_, groups, !threadBuild_, nx_, listSpec, entries,
                                                 binStart, p, count_.get(), widths_.get(), total_.get());
    NGRID_CUDA_CHECK_LAUNCH("countCandidates (pair list)");
  }
  unsigned long long total = 0;  // read back by the scan's synchronisation
  NGRID_CUDA_CHECK(cudaMemcpyAsync(&total, total_.get(), sizeof total, cudaMemcpyDeviceToHost, st));
  // The groups' starts, and at [groups] the slots in all.
  const std::uint64_t slots = scanWithTotal(scanTemp_, widths_.get(), start_.get(), groups + 1, st);
  candidates_ = (long long)total;
  if (slots_.size() < slots) slots_.allocate(slots + slots / 8 + 1024, "pair list: candidates");
  resetBadFlags(bad_.get(), st);
  if (cells_) {
    fillCandidates<<<blocksFor(cells_, kThreads), kThreads, 0, st>>>(s, view(), cells_, !threadBuild_, nx_, listSpec,
                                                                     entries, binStart, p, slots_.get(), ref_.get(),
                                                                     bad_.get());
    NGRID_CUDA_CHECK_LAUNCH("fillCandidates (pair list)");
  }
  requireFilledAsCounted(st);
}

void PairListGpu::buildOnePass(ConstStateView s, std::size_t groups, const SearchEntry* entries,
                               const std::uint32_t* binStart, const ExactSearchSpec& listSpec, const SphParams& p,
                               cudaStream_t st) {
  if (caps_.size() < groups + 2) caps_.allocate(groups + 2, "pair list: one-pass capacities");
  if (!overflow_.size()) overflow_.allocate(1, "pair list: one-pass overflow");
  onePassCapacities<<<blocksFor(groups + 1, kThreads), kThreads, 0, st>>>(widths_.get(), groups, room_, caps_.get());
  NGRID_CUDA_CHECK_LAUNCH("onePassCapacities (pair list)");
  const std::uint64_t slots = scanWithTotal(scanTemp_, caps_.get(), start_.get(), groups + 1, st);
  NGRID_CUDA_CHECK(cudaMemsetAsync(total_.get(), 0, sizeof(unsigned long long), st));
  NGRID_CUDA_CHECK(cudaMemsetAsync(overflow_.get(), 0, sizeof(unsigned), st));
  if (slots_.size() < slots + slots / 32) slots_.allocate(slots + slots / 8 + 1024, "pair list: candidates");
  fillCandidatesCapped<<<blocksFor(groups * kListGroup, kThreads), kThreads, 0, st>>>(
      s, view(), cells_, groups, !threadBuild_, nx_, listSpec, entries, binStart, p, count_.get(), slots_.get(),
      ref_.get(), widths_.get(), total_.get(), overflow_.get());
  NGRID_CUDA_CHECK_LAUNCH("fillCandidatesCapped (pair list)");
  unsigned over = 0;
  unsigned long long total = 0;
  NGRID_CUDA_CHECK(cudaMemcpyAsync(&over, overflow_.get(), sizeof over, cudaMemcpyDeviceToHost, st));
  NGRID_CUDA_CHECK(cudaMemcpyAsync(&total, total_.get(), sizeof total, cudaMemcpyDeviceToHost, st));
  NGRID_CUDA_CHECK(cudaStreamSynchronize(st));
  candidates_ = (long long)total;
  if (!over) return;
  // Some groups found more candidates than their room: they move past the slots in use (the
  // allocation grown if it has no room for them, the others' slots kept) and fill again there.
  if (need_.size() < groups + 2) {
    need_.allocate(groups + 2, "pair list: overflowing groups");
    at_.allocate(groups + 2, "pair list: moved starts");
  }
  overflowSlots<<<blocksFor(groups + 1, kThreads), kThreads, 0, st>>>(widths_.get(), caps_.get(), groups, need_.get());
  NGRID_CUDA_CHECK_LAUNCH("overflowSlots (pair list)");
  const std::uint64_t extra = scanWithTotal(scanTemp_, need_.get(), at_.get(), groups + 1, st);
  if (slots + extra > slots_.size()) {  // grow, keeping the groups filled in place
    DeviceArray<std::uint32_t> grown;
    grown.allocate(slots + extra + (slots + extra) / 8 + 1024, "pair list: candidates");
    NGRID_CUDA_CHECK(cudaMemcpyAsync(grown.get(), slots_.get(), slots * sizeof(std::uint32_t),
                                     cudaMemcpyDeviceToDevice, st));
    NGRID_CUDA_CHECK(cudaStreamSynchronize(st));  // before the old allocation is freed
    slots_ = std::move(grown);
  }
  moveOverflowing<<<blocksFor(groups, kThreads), kThreads, 0, st>>>(widths_.get(), caps_.get(), at_.get(), groups, slots,
                                                                   start_.get());
  NGRID_CUDA_CHECK_LAUNCH("moveOverflowing (pair list)");
  resetBadFlags(bad_.get(), st);
  refillOverflowing<<<blocksFor(groups * kListGroup, kThreads), kThreads, 0, st>>>(
      s, view(), cells_, groups, !threadBuild_, nx_, listSpec, entries, binStart, p, widths_.get(), caps_.get(),
      slots_.get(), bad_.get());
  NGRID_CUDA_CHECK_LAUNCH("refillOverflowing (pair list)");
  requireFilledAsCounted(st);
  ++relocations_;
}

void PairListGpu::interact(ConstStateView src, Vec4* res, GridDims g, int k0, int k1, const SphParams& p,
                           unsigned* maxima, cudaStream_t st) {
  const std::size_t layer = std::size_t(g.nx) * std::size_t(g.ny);
  const std::size_t c0 = layer * std::size_t(k0), c1 = layer * std::size_t(k1);
  if (c0 < first_ || c1 > first_ + cells_)
    throw std::logic_error("CUDA pair list: layers [" + std::to_string(k0) + ", " + std::to_string(k1) +
                           ") lie outside the cells listed");
  if (c1 <= c0) return;
  if (inner() && prunePending_) {
    if (walk_ == Walk::Prefetch) {  // the walk of the list prunes the inner list as it goes
      if (c0 != first_ || c1 != first_ + cells_)
        throw std::logic_error("CUDA pair list: a pruning walk must cover the listed cells in one interaction");
      allocateInner();
      NGRID_CUDA_CHECK(cudaMemsetAsync(innerTotal_.get(), 0, sizeof(unsigned long long), st));
      const PruneTargets pt{innerSlots_.get(), innerCount_.get(), innerRef_.get(), innerReach2(support_, innerSkin_),
                            innerTotal_.get()};
      fusedFor<false, true>(p)<<<blocksFor(c1 - c0, kThreads), kThreads, 0, st>>>(src, res, view(), c0, c1, p, maxima,
                                                                                 pt);
      NGRID_CUDA_CHECK_LAUNCH("interactListed (pair list, pruning)");
      prunePending_ = false;
      innerTotalUnread_ = true;
      lastStream_ = st;
      return;
    }
    prune(src, p, st);  // the other walks: a pass of its own first
  }
  const ListedKernel walk = walk_ == Walk::Plain      ? interactListedPlain
                            : walk_ == Walk::Prefetch ? fusedFor<false>(p)
                                                      : fusedFor<true>(p);
  walk<<<blocksFor(c1 - c0, kThreads), kThreads, 0, st>>>(src, res, walkView(), c0, c1, p, maxima, PruneTargets{});
  NGRID_CUDA_CHECK_LAUNCH("interactListed (pair list)");
}

ListDisplacement2 PairListGpu::displacement2(ConstStateView s, const SphParams& p, cudaStream_t st) {
  NGRID_CUDA_CHECK(cudaMemsetAsync(worst_.get(), 0, 2 * sizeof(unsigned), st));
  if (cells_) {
    // A prune pending (after a build): the inner list is made anew at the next walk, 0 for it.
    const unsigned blocks = std::min(blocksFor(cells_, kDisplacementThreads), kDisplacementBlocks);
    maxDisplacement<<<blocks, kDisplacementThreads, 0, st>>>(s, first_, cells_, ref_.get(),
                                                                     inner() && !prunePending_ ? innerRef_.get() : nullptr,
                                                                     p, worst_.get());
    NGRID_CUDA_CHECK_LAUNCH("maxDisplacement (pair list)");
  }
  unsigned bits[2] = {0, 0};
  NGRID_CUDA_CHECK(cudaMemcpyAsync(bits, worst_.get(), sizeof bits, cudaMemcpyDeviceToHost, st));
  NGRID_CUDA_CHECK(cudaStreamSynchronize(st));
  ListDisplacement2 d;
  std::memcpy(&d.outer, &bits[0], sizeof d.outer);
  std::memcpy(&d.inner, &bits[1], sizeof d.inner);
  return d;
}

void PairListGpu::allocateInner() {
  if (innerSlots_.size() < slots_.size()) innerSlots_.allocate(slots_.size(), "pair list: inner candidates");
  if (innerCount_.size() < count_.size()) {
    innerCount_.allocate(count_.size(), "pair list: inner counts");
    innerRef_.allocate(count_.size(), "pair list: inner reference positions");
  }
  if (!innerTotal_.size()) innerTotal_.allocate(1, "pair list: inner total");
}

PairListStats PairListGpu::stats() const {
  if (innerTotalUnread_) {  // the last pruning walk's count
    unsigned long long total = 0;
    NGRID_CUDA_CHECK(cudaMemcpyAsync(&total, innerTotal_.get(), sizeof total, cudaMemcpyDeviceToHost, lastStream_));
    NGRID_CUDA_CHECK(cudaStreamSynchronize(lastStream_));
    innerCandidates_ = (long long)total;
    innerTotalUnread_ = false;
  }
  return {candidates_, deviceBytes(), relocations_, inner() ? innerCandidates_ : 0};
}

void PairListGpu::prune(ConstStateView s, const SphParams& p, cudaStream_t st) {
  if (!inner()) throw std::logic_error("CUDA pair list: a prune without an inner skin");
  allocateInner();
  NGRID_CUDA_CHECK(cudaMemsetAsync(innerTotal_.get(), 0, sizeof(unsigned long long), st));
  if (cells_) {
    pruneList<<<blocksFor(cells_, kThreads), kThreads, 0, st>>>(s, view(), cells_, innerReach2(support_, innerSkin_), p,
                                                               innerSlots_.get(), innerCount_.get(), innerRef_.get(),
                                                               innerTotal_.get());
    NGRID_CUDA_CHECK_LAUNCH("pruneList (pair list)");
  }
  unsigned long long total = 0;
  NGRID_CUDA_CHECK(cudaMemcpyAsync(&total, innerTotal_.get(), sizeof total, cudaMemcpyDeviceToHost, st));
  NGRID_CUDA_CHECK(cudaStreamSynchronize(st));
  innerCandidates_ = (long long)total;
  innerTotalUnread_ = false;
  prunePending_ = false;
}

void PairListGpu::setWalk(const std::string& walk) {
  if (walk != "fused" && walk != "prefetch" && walk != "plain")
    throw std::invalid_argument("gpu.list_walk must be fused, prefetch or plain, got \"" + walk + "\"");
  walk_ = walk == "plain" ? Walk::Plain : walk == "prefetch" ? Walk::Prefetch : Walk::Fused;
}

void PairListGpu::setBuild(const std::string& build) {
  if (build != "warp" && build != "thread")
    throw std::invalid_argument("gpu.list_build must be warp or thread, got \"" + build + "\"");
  threadBuild_ = build == "thread";
}

void PairListGpu::setRoom(double room) {
  if (!(room >= 0.0 && room <= 4.0))
    throw std::invalid_argument("gpu.list_room must lie in [0, 4], got " + std::to_string(room));
  room_ = float(room);
}

std::vector<Vec4> PairListGpu::reference(cudaStream_t st) const {
  std::vector<Vec4> out(cells_);
  if (cells_) NGRID_CUDA_CHECK(cudaMemcpyAsync(out.data(), ref_.get(), cells_ * sizeof(Vec4), cudaMemcpyDeviceToHost, st));
  NGRID_CUDA_CHECK(cudaStreamSynchronize(st));
  return out;
}

std::size_t PairListGpu::deviceBytes() const {
  return start_.bytes() + widths_.bytes() + caps_.bytes() + need_.bytes() + at_.bytes() + count_.bytes() +
         slots_.bytes() + ref_.bytes() + total_.bytes() + worst_.bytes() + bad_.bytes() + overflow_.bytes() +
         scanTemp_.bytes() + innerCount_.bytes() + innerSlots_.bytes() + innerRef_.bytes() + innerTotal_.bytes();
}

}  // namespace ngrid::cuda
