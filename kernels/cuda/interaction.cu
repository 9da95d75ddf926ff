// The WCSPH interaction of the neighbourhood grid on the GPU (physics.model = "wcsph"): one neighbour
// pass that leaves each cell's acceleration and density rate (interactionResult) and accumulates the
// time step's maxima. Every cell adds its neighbours with WcsphAccumulator::addFluid / addBoundary in
// its stencil order and ends with finishInteraction, exactly as interactionCell does on the CPU
// (kernels/wcsph_cell.hpp): the tiled kernels visit the union program of gather_tiles.cuh, mark the
// pairs within the support from the staged positions and run the pair terms of the marked ones in
// entry order (what an unmarked entry would add on the CPU is nothing: the pair lies beyond the
// support; a marked filler or void cell adds nothing either, by its id, in addFluid / addBoundary as
// on the CPU); the direct kernel is gatherInteractionCell itself.
#include "gather_tiles.cuh"
#include "kernels/ngrid_gather.hpp"
#include "kernels/wcsph_cell.hpp"
#include "wcsph_steps.cuh"

namespace ngrid::cuda::tiles {
namespace {

// A marked neighbour: its position and pressure (staged), velocity and density, and id (its type).
struct Neighbour {
  Vec4 posp, veld;
  std::uint32_t id;
};

// The pair terms of one group of the program (its layer staged at `lay`, the thread's centre) into
// the CPT cells' sums; nbase: the global index of the thread's column on the group's layer.
template <int CPT>
__device__ __forceinline__ void interactGroup(const Staged& st, const Vec4* lay, ConstStateView src, std::size_t nbase,
                                              int4 grp, float h2Loose, const SphParams& p, const Cells<CPT>& cl,
                                              WcsphAccumulator (&acc)[CPT]) {
  for (int cb = grp.x; cb < grp.y; cb += 32) {
    unsigned mask[CPT];
    markWithinH<CPT>(st, lay, cb, min(32, grp.y - cb), h2Loose, cl, mask);
#pragma unroll
    for (int c = 0; c < CPT; ++c) {
      const bool fluid = isFluid(cl.id[c], p);
      forEachMarked(
          st, cb, cl.take[c] ? mask[c] : 0u,
          [&](int2 e) {
            const std::size_t n = nbase + std::ptrdiff_t(e.y);
            return Neighbour{lay[e.x], src.veld[n], src.id[n]};
          },
          [&](const Neighbour& b) {
            if (fluid) acc[c].addFluid(cl.pi[c], cl.vi[c], b.posp, b.veld, b.id, p);
            else acc[c].addBoundary(cl.pi[c], cl.vi[c], b.posp, b.veld, b.id, p);
          });
    }
  }
}

// Streaming: calls f(grp, kk, lay) for each group whose layer kk = k + r lies in the grid, in program
// order as forEachGroup does, with that layer staged in one of two slots; the next group's layer is
// copied (cp.async) into the other slot while this one is computed. `staged` counts the layers the
// block has staged (the parity of the next slot). Every thread of the block calls it: it synchronises
// once per group, and a slot is overwritten only after every thread has passed the __syncthreads()
// that follows its last use.
template <int kThreads, class F>
__device__ __forceinline__ void streamGroups(const Staged& st, const Vec4* posp, GridDims g, int gi0, int gj0, int k,
                                             int center, int& staged, F&& f) {
  auto nextGroup = [&](int r) {
    for (; r < st.nGroups; ++r) {
      const int kk = k + st.grp[r].z;
      if (kk >= 0 && kk < g.nz) break;
    }
    return r;
  };
  int r = nextGroup(0);
  if (r < st.nGroups) stagePlane<kThreads, true>(st.slot(staged), st, posp, g, gi0, gj0, k + st.grp[r].z);
  while (r < st.nGroups) {
    __pipeline_wait_prior(0);
    __syncthreads();
    const int4 grp = st.grp[r];
    const Vec4* lay = st.slot(staged) + center;
    ++staged;
    const int rn = nextGroup(r + 1);
    if (rn < st.nGroups) stagePlane<kThreads, true>(st.slot(staged), st, posp, g, gi0, gj0, k + st.grp[rn].z);
    f(grp, k + grp.z, lay);
    r = rn;
  }
}

// The thread's cells of layers k .. k + CPT - 1 that exist: their maxima into m and results into res.
template <int CPT>
__device__ __forceinline__ void finishCells(Vec4* res, GridDims g, const Column& col, int k, const Cells<CPT>& cl,
                                            const WcsphAccumulator (&acc)[CPT], const SphParams& p, StepMaxima& m) {
#pragma unroll
  for (int c = 0; c < CPT; ++c)
    if (col.on(k + c)) res[g.index(col.i, col.j, k + c)] = finishInteraction(acc[c], cl.vi[c], cl.id[c], p, m);
}

// The block's chunk of layers [kb, ke) of its tile, CPT cells a thread; kStream: the layers streamed
// through two slots, else the ring of 2 hz + CPT layers (as gatherTiled of gather.cu).
template <int CPT, int TI, int TJ, bool kStream>
__global__ void __launch_bounds__(TI* TJ, 1) interactTiled(ConstStateView src, Vec4* res, GridDims g, int k0, int k1,
                                                        int kChunk, Program pg, SphParams p, float h2Loose,
                                                        unsigned* maxima) {
  static_assert(CPT >= 1 && CPT <= 4, "cells per thread");
  constexpr int kThreads = TI * TJ;
  extern __shared__ __align__(16) unsigned char smem[];
  const int TW = TI + 2 * pg.hx, TH = TJ + 2 * pg.hy;
  const int i0 = blockIdx.x * TI, j0 = blockIdx.y * TJ, gi0 = i0 - pg.hx, gj0 = j0 - pg.hy;
  const int kb = k0 + blockIdx.z * kChunk, ke = min(k1, kb + kChunk);
  const int tx = threadIdx.x % TI, ty = threadIdx.x / TI;
  const Column col{i0 + tx, j0 + ty, ke, (ty + pg.hy) * TW + tx + pg.hx, i0 + tx < g.nx && j0 + ty < g.ny};
  const Staged st = carveShared<CPT>(smem, pg, TW, TH, kStream ? kStreamLayers : ringLayers(pg.hz, CPT), kb - pg.hz);
  stageProgram<CPT>(st, pg, g.nx);
  if (kStream) __syncthreads();  // the groups are read before the first staged layer's barrier
  else
    for (int kk = kb - pg.hz; kk < kb + pg.hz; ++kk) stageLayer<kThreads>(st, src.posp, g, gi0, gj0, kk);
  const std::size_t layer = std::size_t(g.nx) * std::size_t(g.ny);
  const std::size_t column = std::size_t(col.j) * g.nx + std::size_t(col.i);
  StepMaxima m;
  int staged = 0;
  for (int k = kb; k < ke; k += CPT) {
    if (!kStream) {
#pragma unroll
      for (int c = 0; c < CPT; ++c) stageLayer<kThreads>(st, src.posp, g, gi0, gj0, k + pg.hz + c);
      __syncthreads();
    }
    Cells<CPT> cl;
    loadCells<CPT, !kStream>(st, src, g, col, k, p, cl);
    WcsphAccumulator acc[CPT];
    // A warp whose cells are all fillers or void cells (the air of a tank: src/void_cells.hpp) skips
    // the pair terms it would not add (it still stages its share of the layers).
    bool any = false;
#pragma unroll
    for (int c = 0; c < CPT; ++c) any = any || cl.take[c];
    const bool warpWorks = __any_sync(0xffffffffu, any);
    auto group = [&](int4 grp, int kk, const Vec4* lay) {
      if (warpWorks) interactGroup<CPT>(st, lay, src, layer * std::size_t(kk) + column, grp, h2Loose, p, cl, acc);
    };
    if (kStream) streamGroups<kThreads>(st, src.posp, g, gi0, gj0, k, col.center, staged, group);
    else forEachGroup(st, g.nz, k, col.center, group);
    finishCells<CPT>(res, g, col, k, cl, acc, p, m);
    if (!kStream) __syncthreads();
  }
  __syncthreads();
  blockMaxima(m, reinterpret_cast<float*>(smem), maxima);
}

// One thread per cell, the shared gather function as it is.
__global__ void interactDirect(ConstStateView src, Vec4* res, GridDims g, const CellOffset* stencil, int nStencil,
                               int k0, int k1, SphParams p, unsigned* maxima) {
  extern __shared__ CellOffset sStencil[];
  for (int s = threadIdx.x; s < nStencil; s += blockDim.x) sStencil[s] = stencil[s];
  __syncthreads();
  StepMaxima m;
  int i, j, k;
  if (cellOf(g, k0, k1, i, j, k)) gatherInteractionCell(src, res, g, sStencil, nStencil, i, j, k, p, m);
  __syncthreads();
  blockMaxima(m, reinterpret_cast<float*>(sStencil), maxima);
}

constexpr unsigned kDirectThreads = 128;

}  // namespace

const void* interactionKernel(int cpt, int shape, bool stream) {
  const void* f = nullptr;
  withTile(cpt, shape, [&](auto C, auto TI, auto TJ) {
    constexpr int c = decltype(C)::value, ti = decltype(TI)::value, tj = decltype(TJ)::value;
    f = stream ? reinterpret_cast<const void*>(interactTiled<c, ti, tj, true>)
               : reinterpret_cast<const void*>(interactTiled<c, ti, tj, false>);
  });
  return f;
}

const void* interactionDirectKernel() { return reinterpret_cast<const void*>(interactDirect); }

void launchInteraction(const InteractionLaunch& l, ConstStateView src, Vec4* res, GridDims g, int k0, int k1,
                       const Program& pg, const SphParams& p, float h2Loose, unsigned* maxima, cudaStream_t s) {
  withTile(l.cpt, l.shape, [&](auto C, auto TI, auto TJ) {
    constexpr int c = decltype(C)::value, ti = decltype(TI)::value, tj = decltype(TJ)::value;
    if (l.stream)
      interactTiled<c, ti, tj, true><<<l.grid, ti * tj, l.smem, s>>>(src, res, g, k0, k1, l.kChunk, pg, p, h2Loose,
                                                                    maxima);
    else
      interactTiled<c, ti, tj, false><<<l.grid, ti * tj, l.smem, s>>>(src, res, g, k0, k1, l.kChunk, pg, p, h2Loose,
                                                                     maxima);
  });
  NGRID_CUDA_CHECK_LAUNCH("interactTiled");
}

std::size_t directSmem(int nStencil) {
  const std::size_t st = std::size_t(nStencil) * sizeof(CellOffset), mx = kMaximaScratchFloats * sizeof(float);
  return st > mx ? st : mx;
}

void launchInteractionDirect(ConstStateView src, Vec4* res, GridDims g, int k0, int k1, const CellOffset* stencil,
                             int nStencil, const SphParams& p, unsigned* maxima, cudaStream_t s) {
  const std::size_t cells = std::size_t(g.nx) * g.ny * std::size_t(k1 - k0);
  interactDirect<<<blocksFor(cells, kDirectThreads), kDirectThreads, directSmem(nStencil), s>>>(src, res, g, stencil,
                                                                                              nStencil, k0, k1, p, maxima);
  NGRID_CUDA_CHECK_LAUNCH("interactDirect");
}

}  // namespace ngrid::cuda::tiles
