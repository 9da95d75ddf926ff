#include <algorithm>
#include <cstdlib>
#include <map>
#include <tuple>
#include <type_traits>
#include <sstream>
#include <stdexcept>

#include "gather.cuh"
#include "gather_tiles.cuh"
#include "kernels/cell_update.hpp"
#include "kernels/ngrid_gather.hpp"

namespace ngrid::cuda {
namespace {

using namespace tiles;

// ---- direct: one thread per cell, the shared gather functions as they are ----

__global__ void densityDirect(ConstStateView src, StateView dst, GridDims g, const CellOffset* stencil, int nStencil,
                              int k0, int k1, SphParams p) {
  extern __shared__ CellOffset sStencil[];
  for (int s = threadIdx.x; s < nStencil; s += blockDim.x) sStencil[s] = stencil[s];
  __syncthreads();
  int i, j, k;
  if (cellOf(g, k0, k1, i, j, k)) gatherDensityCell(src, dst, g, sStencil, nStencil, i, j, k, p);
}

__global__ void forcesDirect(ConstStateView src, StateView dst, GridDims g, const CellOffset* stencil, int nStencil,
                             int k0, int k1, SphParams p, BadFlags* bad, int call) {
  extern __shared__ CellOffset sStencil[];
  for (int s = threadIdx.x; s < nStencil; s += blockDim.x) sStencil[s] = stencil[s];
  __syncthreads();
  int i, j, k;
  if (cellOf(g, k0, k1, i, j, k) && !gatherForcesCell(src, dst, g, sStencil, nStencil, i, j, k, p))
    markBad(bad, call, (long long)g.index(i, j, k));
}

// ---- tiled (gather_tiles.cuh): Mueller's density and forces over the ring of staged layers ----

template <int CPT>
__device__ __forceinline__ void tiledDensity(const Staged& st, GridDims g, const Column& col, int k,
                                             const SphParams& p, Cells<CPT>& cl) {
  DensityAccumulator acc[CPT];
  forEachGroup(st, g.nz, k, col.center, [&](int4 grp, int, const Vec4* lay) {
#pragma unroll 4
    for (int s = grp.x; s < grp.y; ++s) {
      float poison[4];
      const int e = entryPoisons<CPT>(st, s, poison);
      const Vec4 q = lay[e];
#pragma unroll
      for (int c = 0; c < CPT; ++c) acc[c].add(cl.pi[c], Vec4{q.x + poison[c], q.y, q.z, statePressure(q)}, p);
    }
  });
#pragma unroll
  for (int c = 0; c < CPT; ++c) {
    cl.ok[c] = true;
    if (cl.take[c]) finishDensity(acc[c], cl.pi[c], cl.vi[c], p);
  }
}

// A marked neighbour of the forces: its position and pressure (staged), velocity and density.
struct PosVel {
  Vec4 posp, veld;
};

template <int CPT>
__device__ __forceinline__ void tiledForces(const Staged& st, ConstStateView src, GridDims g, const Column& col, int k,
                                            float h2Loose, const SphParams& p, Cells<CPT>& cl) {
  ForceAccumulator acc[CPT];
  const std::size_t layer = std::size_t(g.nx) * std::size_t(g.ny);
  forEachGroup(st, g.nz, k, col.center, [&](int4 grp, int kk, const Vec4* lay) {
    const std::size_t nbase = layer * std::size_t(kk) + std::size_t(col.j) * g.nx + std::size_t(col.i);
    for (int cb = grp.x; cb < grp.y; cb += 32) {
      unsigned mask[CPT];
      markWithinH<CPT>(st, lay, cb, min(32, grp.y - cb), h2Loose, cl, mask);
#pragma unroll
      for (int c = 0; c < CPT; ++c)
        forEachMarked(
            st, cb, cl.take[c] ? mask[c] : 0u,
            [&](int2 e) { return PosVel{lay[e.x], src.veld[nbase + std::ptrdiff_t(e.y)]}; },
            [&](const PosVel& n) { acc[c].add(cl.pi[c], cl.vi[c], n.posp, n.veld, p); });
    }
  });
#pragma unroll
  for (int c = 0; c < CPT; ++c) {
    cl.ok[c] = true;
    if (cl.take[c]) cl.ok[c] = finishForces(acc[c], cl.pi[c], cl.vi[c], p);
  }
}

// Writes the thread's cells to dst; forces flag the cells whose new state is not finite.
template <bool kForces, int CPT>
__device__ __forceinline__ void writeCells(StateView dst, GridDims g, const Column& col, int k, const Cells<CPT>& cl,
                                           BadFlags* bad, int call) {
#pragma unroll
  for (int c = 0; c < CPT; ++c) {
    if (!col.on(k + c)) continue;
    const std::size_t cc = g.index(col.i, col.j, k + c);
    writeCell(dst, cc, cl.pi[c], cl.vi[c], cl.id[c]);
    if (kForces && !cl.ok[c]) markBad(bad, call, (long long)cc);
  }
}

template <bool kForces, int CPT, int TI, int TJ>
__global__ void __launch_bounds__(TI* TJ, 1) gatherTiled(ConstStateView src, StateView dst, GridDims g, int k0, int k1,
                                                      int kChunk, Program pg, SphParams p, float h2Loose,
                                                      BadFlags* bad, int call) {
  static_assert(CPT >= 1 && CPT <= 4, "cells per thread");
  extern __shared__ __align__(16) unsigned char smem[];
  const int TW = TI + 2 * pg.hx, TH = TJ + 2 * pg.hy;
  const int i0 = blockIdx.x * TI, j0 = blockIdx.y * TJ;
  const int kb = k0 + blockIdx.z * kChunk, ke = min(k1, kb + kChunk);
  const int tx = threadIdx.x % TI, ty = threadIdx.x / TI;
  const Column col{i0 + tx, j0 + ty, ke, (ty + pg.hy) * TW + tx + pg.hx, i0 + tx < g.nx && j0 + ty < g.ny};
  const Staged st = carveShared<CPT>(smem, pg, TW, TH, ringLayers(pg.hz, CPT), kb - pg.hz);
  stageProgram<CPT>(st, pg, g.nx);
  for (int kk = kb - pg.hz; kk < kb + pg.hz; ++kk) stageLayer<TI * TJ>(st, src.posp, g, i0 - pg.hx, j0 - pg.hy, kk);

  for (int k = kb; k < ke; k += CPT) {
#pragma unroll
    for (int c = 0; c < CPT; ++c) stageLayer<TI * TJ>(st, src.posp, g, i0 - pg.hx, j0 - pg.hy, k + pg.hz + c);
    __syncthreads();
    Cells<CPT> cl;
    loadCells<CPT>(st, src, g, col, k, p, cl);
    if (kForces) tiledForces<CPT>(st, src, g, col, k, h2Loose, p, cl);
    else tiledDensity<CPT>(st, g, col, k, p, cl);
    writeCells<kForces, CPT>(dst, g, col, k, cl, bad, call);
    __syncthreads();
  }
}

const void* tiledKernel(bool forces, int cpt, int v) {
  const void* f = nullptr;
  withTile(cpt, v, [&](auto C, auto TI, auto TJ) {
    constexpr int c = decltype(C)::value, ti = decltype(TI)::value, tj = decltype(TJ)::value;
    f = forces ? reinterpret_cast<const void*>(gatherTiled<true, c, ti, tj>)
               : reinterpret_cast<const void*>(gatherTiled<false, c, ti, tj>);
  });
  return f;
}

constexpr unsigned kDirectThreads = 128;

}  // namespace

void GridGather::configure(const DeviceInfo& dev, const GpuTuning& t) {
  dev_ = dev;
  const std::string& mode = t.gather;
  if (mode == "tiled") cellsPerThread_ = 2;
  else if (mode == "tiled1") cellsPerThread_ = 1;
  else if (mode == "tiled4") cellsPerThread_ = 4;
  else if (mode != "direct")
    throw std::invalid_argument("CUDA backend: gpu.gather must be tiled, tiled1, tiled4 or direct, got \"" + mode + "\"");
  if (t.staging != "auto" && t.staging != "ring" && t.staging != "stream")
    throw std::invalid_argument("CUDA backend: GpuTuning::staging must be auto, ring or stream, got \"" + t.staging +
                                "\"");
  mode_ = mode;
  staging_ = t.staging;
  const int optin = int(dev_.sharedPerBlockOptin);
  for (int cpt : {1, 2, 4})
    for (int v = 0; v < kNumShapes; ++v) {
      for (bool f : {false, true})
        NGRID_CUDA_CHECK(cudaFuncSetAttribute(tiledKernel(f, cpt, v), cudaFuncAttributeMaxDynamicSharedMemorySize, optin));
      for (bool stream : {false, true})
        NGRID_CUDA_CHECK(cudaFuncSetAttribute(interactionKernel(cpt, v, stream),
                                              cudaFuncAttributeMaxDynamicSharedMemorySize, optin));
    }
  // The direct kernels keep the stencil in shared memory (setStencil bounds it by the opt-in size).
  for (const void* f : {reinterpret_cast<const void*>(densityDirect), reinterpret_cast<const void*>(forcesDirect),
                        interactionDirectKernel()})
    NGRID_CUDA_CHECK(cudaFuncSetAttribute(f, cudaFuncAttributeMaxDynamicSharedMemorySize, optin));
}

void GridGather::setStencil(const std::vector<CellOffset>& st) {
  nStencil_ = int(st.size());
  if (directSmem(nStencil_) > dev_.sharedPerBlockOptin)
    throw std::invalid_argument("CUDA backend: a stencil of " + std::to_string(nStencil_) +
                                " cells does not fit one block's shared memory (" +
                                std::to_string(dev_.sharedPerBlockOptin) + " bytes)");
  hx_ = hy_ = hz_ = 0;
  for (const CellOffset& o : st) {
    hx_ = std::max(hx_, std::abs(o.di));
    hy_ = std::max(hy_, std::abs(o.dj));
    hz_ = std::max(hz_, std::abs(o.dk));
  }
  // Several cells per thread need the stencil in (dk, dj, di) order, each offset once (as
  // buildStencil makes it); any other order is kept exactly with one cell per thread.
  bool lexicographic = true;
  for (std::size_t s = 1; s < st.size(); ++s) {
    const CellOffset a = st[s - 1], b = st[s];
    if (!(a.dk < b.dk || (a.dk == b.dk && (a.dj < b.dj || (a.dj == b.dj && a.di < b.di))))) lexicographic = false;
  }
  const int cpt = lexicographic ? cellsPerThread_ : 1;
  std::vector<int4> ent, grp;
  if (cpt == 1) {
    for (std::size_t s = 0; s < st.size(); ++s) {
      if (grp.empty() || grp.back().z != st[s].dk) grp.push_back(make_int4(int(s), int(s), st[s].dk, 0));
      grp.back().y = int(s) + 1;
      ent.push_back(make_int4(st[s].di, st[s].dj, 1, 0));
    }
  } else {
    std::map<std::tuple<int, int, int>, bool> in;
    for (const CellOffset& o : st) in[{o.dk, o.dj, o.di}] = true;
    for (int r = -hz_; r <= hz_ + cpt - 1; ++r) {
      const int begin = int(ent.size());
      for (int dj = -hy_; dj <= hy_; ++dj)
        for (int di = -hx_; di <= hx_; ++di) {
          int flags = 0;
          for (int c = 0; c < cpt; ++c)
            if (in.count({r - c, dj, di})) flags |= 1 << c;
          if (flags) ent.push_back(make_int4(di, dj, flags, 0));
        }
      if (int(ent.size()) > begin) grp.push_back(make_int4(begin, int(ent.size()), r, 0));
    }
  }
  progCpt_ = cpt;
  nEntries_ = int(ent.size());
  nGroups_ = int(grp.size());
  offsets_.allocate(st.size(), "stencil");
  entries_.allocate(ent.size(), "stencil program");
  groups_.allocate(grp.size(), "stencil program");
  if (!st.empty()) {
    NGRID_CUDA_CHECK(cudaMemcpy(offsets_.get(), st.data(), st.size() * sizeof(CellOffset), cudaMemcpyHostToDevice));
    NGRID_CUDA_CHECK(cudaMemcpy(entries_.get(), ent.data(), ent.size() * sizeof(int4), cudaMemcpyHostToDevice));
    NGRID_CUDA_CHECK(cudaMemcpy(groups_.get(), grp.data(), grp.size() * sizeof(int4), cudaMemcpyHostToDevice));
  }
  density_ = plan(kDensityPass);
  forces_ = plan(kForcesPass);
  interaction_ = plan(kInteractionPass);
}

namespace {

// Resident threads per SM beyond which the interaction's plan prefers the cheaper staging: 16 warps
// hide the latency of the pair terms' neighbour loads well enough that the halo loads decide.
constexpr int kEnoughThreads = 512;

}  // namespace

GridGather::Plan GridGather::plan(Pass pass) const {
  Plan pl;
  if (mode_ == "direct" || nStencil_ == 0) return pl;
  const Program pg{entries_.get(), groups_.get(), nEntries_, nGroups_, hx_, hy_, hz_};
  // Mueller (as measured): the ring on the largest shape that fits. The interaction: the ring or the
  // stream, whichever keeps more threads resident (up to kEnoughThreads), the ring and the larger
  // shape first on a tie (the ring stages each layer once per chunk, the stream once per k-step).
  int best = 0;
  for (bool stream : {false, true}) {
    if (stream && (pass != kInteractionPass || staging_ == "ring")) continue;
    if (!stream && pass == kInteractionPass && staging_ == "stream") continue;
    for (int v = 0; v < kNumShapes; ++v) {
      const int threads = kShapes[v].ti * kShapes[v].tj;
      const int layers = stream ? kStreamLayers : ringLayers(hz_, progCpt_);
      const std::size_t smem = tiledSmem(layers, progCpt_, kShapes[v].ti, kShapes[v].tj, pg);
      if (smem > dev_.sharedPerBlockOptin) continue;
      const void* kernel = pass == kInteractionPass ? interactionKernel(progCpt_, v, stream)
                                                    : tiledKernel(pass == kForcesPass, progCpt_, v);
      int bps = 0;
      NGRID_CUDA_CHECK(cudaOccupancyMaxActiveBlocksPerMultiprocessor(&bps, kernel, threads, smem));
      if (bps < 1) continue;
      if (pass != kInteractionPass) return Plan{v, smem, bps, false};
      const int resident = std::min(bps * threads, kEnoughThreads);
      if (resident > best) best = resident, pl = Plan{v, smem, bps, stream};
    }
  }
  return pl;  // nothing fits: direct
}

std::string GridGather::describe() const {
  std::ostringstream os;
  auto one = [&](const char* what, const Plan& pl) {
    os << what << " ";
    if (pl.shape < 0) os << "direct";
    else os << "tiled " << kShapes[pl.shape].ti << "x" << kShapes[pl.shape].tj << "x" << progCpt_
            << (pl.stream ? " stream" : "") << " (" << pl.smem / 1024 << " KiB, " << pl.blocksPerSm << "/SM)";
  };
  one("density", density_);
  os << ", ";
  one("forces", forces_);
  os << ", ";
  one("interaction", interaction_);
  return os.str();
}

dim3 GridGather::tiledGrid(const Plan& pl, GridDims g, int nk, int& kChunk) const {
  const int ti = kShapes[pl.shape].ti, tj = kShapes[pl.shape].tj, cpt = progCpt_;
  const long long tiles = (long long)((g.nx + ti - 1) / ti) * ((g.ny + tj - 1) / tj);
  // Chunks of k: a ring block loads 2 hz halo layers beyond its chunk, a streaming block stages every
  // layer of every k-step anew (its chunk costs about what it holds, plus the block's start: the
  // program); pick the chunk (a multiple of the cells per thread) that minimises waves x (chunk +
  // per-block cost).
  const double perBlock = pl.stream ? 0.25 * cpt : 0.15 * 2 * hz_;
  const long long slots = (long long)dev_.smCount * pl.blocksPerSm;
  kChunk = nk;
  double best = 1e300;
  for (int kc = cpt; kc < nk + cpt; kc += cpt) {
    const long long blocks = tiles * ((nk + kc - 1) / kc);
    const double waves = double((blocks + slots - 1) / slots);
    const double cost = waves * (double(std::min(kc, nk)) + perBlock);
    if (cost < best - 1e-9) best = cost, kChunk = kc;
  }
  return dim3(unsigned((g.nx + ti - 1) / ti), unsigned((g.ny + tj - 1) / tj), unsigned((nk + kChunk - 1) / kChunk));
}

void GridGather::launchTiled(bool forces, const Plan& pl, ConstStateView src, StateView dst, GridDims g, int k0,
                             int k1, const SphParams& p, BadFlags* bad, int call, cudaStream_t s) {
  int kChunk = 0;
  const dim3 grid = tiledGrid(pl, g, k1 - k0, kChunk);
  const Program pg{entries_.get(), groups_.get(), nEntries_, nGroups_, hx_, hy_, hz_};
  // Mark pairs up to a hair beyond h: the exact test of the pair term decides.
  const float h2Loose = p.h2 * (1.0f + 1.0f / 4096.0f);
  withTile(progCpt_, pl.shape, [&](auto C, auto TI, auto TJ) {
    constexpr int c = decltype(C)::value, ti = decltype(TI)::value, tj = decltype(TJ)::value;
    if (forces)
      gatherTiled<true, c, ti, tj><<<grid, ti * tj, pl.smem, s>>>(src, dst, g, k0, k1, kChunk, pg, p, h2Loose, bad, call);
    else
      gatherTiled<false, c, ti, tj><<<grid, ti * tj, pl.smem, s>>>(src, dst, g, k0, k1, kChunk, pg, p, h2Loose, bad, call);
  });
  NGRID_CUDA_CHECK_LAUNCH("gatherTiled");
}

void GridGather::density(ConstStateView src, StateView dst, GridDims g, int k0, int k1, const SphParams& p,
                         cudaStream_t s) {
  if (k1 <= k0 || g.nx <= 0 || g.ny <= 0) return;
  if (density_.shape >= 0) return launchTiled(false, density_, src, dst, g, k0, k1, p, nullptr, 0, s);
  const std::size_t cells = std::size_t(g.nx) * g.ny * std::size_t(k1 - k0);
  densityDirect<<<blocksFor(cells, kDirectThreads), kDirectThreads, nStencil_ * sizeof(CellOffset), s>>>(
      src, dst, g, offsets_.get(), nStencil_, k0, k1, p);
  NGRID_CUDA_CHECK_LAUNCH("densityDirect");
}

void GridGather::forces(ConstStateView src, StateView dst, GridDims g, int k0, int k1, const SphParams& p,
                        BadFlags* bad, int call, cudaStream_t s) {
  if (k1 <= k0 || g.nx <= 0 || g.ny <= 0) return;
  if (forces_.shape >= 0) return launchTiled(true, forces_, src, dst, g, k0, k1, p, bad, call, s);
  const std::size_t cells = std::size_t(g.nx) * g.ny * std::size_t(k1 - k0);
  forcesDirect<<<blocksFor(cells, kDirectThreads), kDirectThreads, nStencil_ * sizeof(CellOffset), s>>>(
      src, dst, g, offsets_.get(), nStencil_, k0, k1, p, bad, call);
  NGRID_CUDA_CHECK_LAUNCH("forcesDirect");
}

void GridGather::interact(ConstStateView src, Vec4* res, GridDims g, int k0, int k1, const SphParams& p,
                          unsigned* maxima, cudaStream_t s) {
  if (k1 <= k0 || g.nx <= 0 || g.ny <= 0) return;
  if (interaction_.shape < 0)
    return launchInteractionDirect(src, res, g, k0, k1, offsets_.get(), nStencil_, p, maxima, s);
  InteractionLaunch l{interaction_.shape, progCpt_, interaction_.stream, dim3(), interaction_.smem, 0};
  l.grid = tiledGrid(interaction_, g, k1 - k0, l.kChunk);
  const Program pg{entries_.get(), groups_.get(), nEntries_, nGroups_, hx_, hy_, hz_};
  // The support, a hair wider for the marks: the exact test of the pair term decides.
  launchInteraction(l, src, res, g, k0, k1, pg, p, p.h2 * (1.0f + 1.0f / 4096.0f), maxima, s);
}

}  // namespace ngrid::cuda
