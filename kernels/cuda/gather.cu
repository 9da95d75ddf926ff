#include <algorithm>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "gather.cuh"
#include "kernels/ngrid_gather.hpp"

namespace ngrid::cuda {
namespace {

// ---- direct: one thread per cell, the shared gather functions as they are ----

__device__ __forceinline__ bool cellOf(GridDims g, int k0, int k1, int& i, int& j, int& k) {
  const std::size_t layer = std::size_t(g.nx) * std::size_t(g.ny);
  const std::size_t c = std::size_t(k0) * layer + std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (c >= std::size_t(k1) * layer) return false;
  i = int(c % std::size_t(g.nx));
  const std::size_t r = c / std::size_t(g.nx);
  j = int(r % std::size_t(g.ny));
  k = int(r / std::size_t(g.ny));
  return true;
}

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

// ---- tiled: a block owns a TI x TJ tile of (i, j) and walks k through a chunk of layers,
// keeping the 2 hz + 1 layers its stencil reaches, with an (hx, hy) halo, in a shared-memory ring.
// Each cell still sums its neighbours in stencil order with the same accumulators. ----

struct TiledStencil {
  const int2* entries;  // (di, dj) in stencil order
  const int4* runs;     // (begin, end, dk, 0): the stencil's contiguous runs of equal dk
  int nEntries, nRuns, hx, hy, hz;
};

// What a tiled kernel computes and stages: density (positions staged), forces with positions and
// velocities staged, or forces with positions staged and neighbours' velocities read from global
// memory (half the shared memory, so twice the resident warps).
enum Kind : int { kDensityKind = 0, kForcesShared = 1, kForcesGlobalVel = 2 };

__host__ __device__ constexpr int stagedArrays(int kind) { return kind == kForcesShared ? 2 : 1; }

std::size_t tiledSmem(int kind, int TI, int TJ, const TiledStencil& st) {
  const std::size_t plane = std::size_t(TI + 2 * st.hx) * std::size_t(TJ + 2 * st.hy);
  return std::size_t(stagedArrays(kind)) * std::size_t(2 * st.hz + 1) * plane * sizeof(Vec4) +
         std::size_t(st.nEntries + st.nRuns) * sizeof(int4);
}

template <int kKind, int TI, int TJ>
__global__ void __launch_bounds__(TI* TJ) gatherTiled(ConstStateView src, StateView dst, GridDims g, int k0, int k1,
                                                      int kChunk, TiledStencil st, SphParams p, BadFlags* bad,
                                                      int call) {
  constexpr bool kForces = kKind != kDensityKind;
  extern __shared__ __align__(16) unsigned char smem[];
  const int TW = TI + 2 * st.hx, TH = TJ + 2 * st.hy, plane = TW * TH, R = 2 * st.hz + 1;
  Vec4* sPos = reinterpret_cast<Vec4*>(smem);
  Vec4* sVel = sPos + std::size_t(R) * plane;  // kForcesShared only
  int4* sRun = reinterpret_cast<int4*>(sPos + std::size_t(stagedArrays(kKind)) * R * plane);
  int4* sEnt = sRun + st.nRuns;  // (di, dj, offset in a staged layer, 0)
  for (int s = threadIdx.x; s < st.nRuns; s += blockDim.x) sRun[s] = st.runs[s];
  for (int s = threadIdx.x; s < st.nEntries; s += blockDim.x) {
    const int2 d = st.entries[s];
    sEnt[s] = make_int4(d.x, d.y, d.y * TW + d.x, 0);
  }

  const int i0 = blockIdx.x * TI, j0 = blockIdx.y * TJ;
  const int kb = k0 + blockIdx.z * kChunk, ke = min(k1, kb + kChunk);
  const int tx = threadIdx.x % TI, ty = threadIdx.x / TI;
  const int i = i0 + tx, j = j0 + ty;
  const bool active = i < g.nx && j < g.ny;
  // Every stencil neighbour of every cell of the tile lies inside the grid in i and j.
  const bool interior = i0 - st.hx >= 0 && j0 - st.hy >= 0 && i0 + TI + st.hx <= g.nx && j0 + TJ + st.hy <= g.ny;
  const int kBase = kb - st.hz;  // slot of layer kk: (kk - kBase) % R

  auto loadLayer = [&](int kk) {
    if (kk < 0 || kk >= g.nz) return;
    const int base = ((kk - kBase) % R) * plane;
    for (int e = threadIdx.x; e < plane; e += TI * TJ) {
      const int gi = i0 - st.hx + e % TW, gj = j0 - st.hy + e / TW;
      if (gi < 0 || gj < 0 || gi >= g.nx || gj >= g.ny) continue;
      const std::size_t c = g.index(gi, gj, kk);
      sPos[base + e] = src.posp[c];
      if (kKind == kForcesShared) sVel[base + e] = src.veld[c];
    }
  };
  for (int kk = kb - st.hz; kk < kb + st.hz; ++kk) loadLayer(kk);
  const int center = (ty + st.hy) * TW + tx + st.hx;

  for (int k = kb; k < ke; ++k) {
    loadLayer(k + st.hz);
    __syncthreads();
    if (active) {
      const std::size_t c = g.index(i, j, k);
      const int here = ((k - kBase) % R) * plane + center;
      Vec4 pi = sPos[here];
      Vec4 vi = kKind == kForcesShared ? sVel[here] : src.veld[c];
      const std::uint32_t id = src.id[c];
      bool ok = true;
      if (!isFiller(id, p)) {
        if (kForces) {
          ForceAccumulator acc;
          for (int r = 0; r < st.nRuns; ++r) {
            const int4 run = sRun[r];
            const int kk = k + run.z;
            if (kk < 0 || kk >= g.nz) continue;
            const int base = ((kk - kBase) % R) * plane + center;
            const std::ptrdiff_t gbase = std::ptrdiff_t(c) + std::ptrdiff_t(run.z) * g.nx * g.ny;
            for (int s = run.x; s < run.y; ++s) {
              const int4 d = sEnt[s];
              if (!interior) {
                const int ii = i + d.x, jj = j + d.y;
                if (ii < 0 || jj < 0 || ii >= g.nx || jj >= g.ny) continue;
              }
              const int q = base + d.z;
              if (kKind == kForcesShared) acc.add(pi, vi, sPos[q], sVel[q], p);
              else acc.add(pi, vi, sPos[q], src.veld[gbase + std::ptrdiff_t(d.y) * g.nx + d.x], p);
            }
          }
          integrateParticle(pi, vi, acc.ax, acc.ay, acc.az, p);
          ok = finite4(pi) && finite4(vi);
        } else {
          DensityAccumulator acc;
          for (int r = 0; r < st.nRuns; ++r) {
            const int4 run = sRun[r];
            const int kk = k + run.z;
            if (kk < 0 || kk >= g.nz) continue;
            const int base = ((kk - kBase) % R) * plane + center;
            for (int s = run.x; s < run.y; ++s) {
              const int4 d = sEnt[s];
              if (!interior) {
                const int ii = i + d.x, jj = j + d.y;
                if (ii < 0 || jj < 0 || ii >= g.nx || jj >= g.ny) continue;
              }
              acc.add(pi, sPos[base + d.z], p);
            }
          }
          vi.w = acc.density(p);
          pi.w = pressureOf(vi.w, p);
        }
      }
      dst.posp[c] = pi;
      dst.veld[c] = vi;
      dst.id[c] = id;
      if (kForces && !ok) markBad(bad, call, (long long)c);
    }
    __syncthreads();
  }
}

// The tile shapes, largest first; the first whose shared memory fits the device is used.
struct TileShape {
  int ti, tj;
};
constexpr TileShape kShapes[] = {{32, 16}, {32, 8}, {32, 4}, {16, 4}};
constexpr int kNumShapes = int(sizeof(kShapes) / sizeof(kShapes[0]));

template <int kKind>
const void* tiledKernelOf(int v) {
  switch (v) {
    case 0: return reinterpret_cast<const void*>(gatherTiled<kKind, 32, 16>);
    case 1: return reinterpret_cast<const void*>(gatherTiled<kKind, 32, 8>);
    case 2: return reinterpret_cast<const void*>(gatherTiled<kKind, 32, 4>);
    default: return reinterpret_cast<const void*>(gatherTiled<kKind, 16, 4>);
  }
}

const void* tiledKernel(int kind, int v) {
  return kind == kDensityKind ? tiledKernelOf<kDensityKind>(v)
                              : (kind == kForcesShared ? tiledKernelOf<kForcesShared>(v) : tiledKernelOf<kForcesGlobalVel>(v));
}

template <int kKind>
void launchTiledKind(int v, dim3 grid, std::size_t smem, cudaStream_t s, ConstStateView src, StateView dst, GridDims g,
                     int k0, int k1, int kChunk, const TiledStencil& st, const SphParams& p, BadFlags* bad, int call) {
  const unsigned threads = unsigned(kShapes[v].ti * kShapes[v].tj);
  switch (v) {
    case 0: gatherTiled<kKind, 32, 16><<<grid, threads, smem, s>>>(src, dst, g, k0, k1, kChunk, st, p, bad, call); break;
    case 1: gatherTiled<kKind, 32, 8><<<grid, threads, smem, s>>>(src, dst, g, k0, k1, kChunk, st, p, bad, call); break;
    case 2: gatherTiled<kKind, 32, 4><<<grid, threads, smem, s>>>(src, dst, g, k0, k1, kChunk, st, p, bad, call); break;
    default: gatherTiled<kKind, 16, 4><<<grid, threads, smem, s>>>(src, dst, g, k0, k1, kChunk, st, p, bad, call); break;
  }
  NGRID_CUDA_CHECK_LAUNCH("gatherTiled");
}

constexpr unsigned kDirectThreads = 128;

}  // namespace

void GridGather::configure(const DeviceInfo& dev, const std::string& mode) {
  dev_ = dev;
  std::string m = mode;
  if (m.empty()) {
    const char* env = std::getenv("NGRID_CUDA_GATHER");
    m = env && *env ? env : "tiled";
  }
  if (m != "tiled" && m != "tiledp" && m != "direct")
    throw std::invalid_argument("CUDA backend: gather mode must be tiled, tiledp or direct, got \"" + m + "\"");
  mode_ = m;
  for (int kind = 0; kind < 3; ++kind)
    for (int v = 0; v < kNumShapes; ++v)
      NGRID_CUDA_CHECK(cudaFuncSetAttribute(tiledKernel(kind, v), cudaFuncAttributeMaxDynamicSharedMemorySize,
                                            int(dev_.sharedPerBlockOptin)));
}

void GridGather::setStencil(const std::vector<CellOffset>& st) {
  nStencil_ = int(st.size());
  if (std::size_t(nStencil_) * sizeof(CellOffset) > dev_.sharedPerBlockOptin)
    throw std::invalid_argument("CUDA backend: a stencil of " + std::to_string(nStencil_) +
                                " cells does not fit one block's shared memory (" +
                                std::to_string(dev_.sharedPerBlockOptin) + " bytes)");
  std::vector<int2> ent(st.size());
  std::vector<int4> runs;
  hx_ = hy_ = hz_ = 0;
  for (std::size_t s = 0; s < st.size(); ++s) {
    ent[s] = make_int2(st[s].di, st[s].dj);
    hx_ = std::max(hx_, std::abs(st[s].di));
    hy_ = std::max(hy_, std::abs(st[s].dj));
    hz_ = std::max(hz_, std::abs(st[s].dk));
    if (runs.empty() || runs.back().z != st[s].dk) runs.push_back(make_int4(int(s), int(s), st[s].dk, 0));
    runs.back().y = int(s) + 1;
  }
  nRuns_ = int(runs.size());
  offsets_.allocate(st.size(), "stencil");
  entries_.allocate(ent.size(), "stencil");
  runs_.allocate(runs.size(), "stencil");
  if (!st.empty()) {
    NGRID_CUDA_CHECK(cudaMemcpy(offsets_.get(), st.data(), st.size() * sizeof(CellOffset), cudaMemcpyHostToDevice));
    NGRID_CUDA_CHECK(cudaMemcpy(entries_.get(), ent.data(), ent.size() * sizeof(int2), cudaMemcpyHostToDevice));
    NGRID_CUDA_CHECK(cudaMemcpy(runs_.get(), runs.data(), runs.size() * sizeof(int4), cudaMemcpyHostToDevice));
  }
  density_ = plan(false);
  forces_ = plan(true);
}

GridGather::Plan GridGather::plan(bool forces) const {
  Plan pl;
  if (mode_ == "direct") return pl;
  const TiledStencil st{entries_.get(), runs_.get(), nStencil_, nRuns_, hx_, hy_, hz_};
  // tiled: forces stage velocities too where that fits; tiledp: forces stage positions only.
  std::vector<int> kinds;
  if (!forces) kinds = {kDensityKind};
  else if (mode_ == "tiled") kinds = {kForcesShared, kForcesGlobalVel};
  else kinds = {kForcesGlobalVel};
  for (int kind : kinds)
    for (int v = 0; v < kNumShapes; ++v) {
      const std::size_t smem = tiledSmem(kind, kShapes[v].ti, kShapes[v].tj, st);
      if (smem > dev_.sharedPerBlockOptin) continue;
      int bps = 0;
      NGRID_CUDA_CHECK(cudaOccupancyMaxActiveBlocksPerMultiprocessor(&bps, tiledKernel(kind, v),
                                                                     kShapes[v].ti * kShapes[v].tj, smem));
      if (bps < 1) continue;
      pl.kind = kind;
      pl.variant = v;
      pl.smem = smem;
      pl.blocksPerSm = bps;
      return pl;
    }
  return pl;  // nothing fits: direct
}

std::string GridGather::describe() const {
  std::ostringstream os;
  auto one = [&](const Plan& pl) {
    if (pl.variant < 0) os << "direct";
    else os << (pl.kind == kForcesGlobalVel ? "tiled-positions " : "tiled ") << kShapes[pl.variant].ti << "x" << kShapes[pl.variant].tj << " (" << pl.smem / 1024 << " KiB, "
            << pl.blocksPerSm << "/SM)";
  };
  os << "density ";
  one(density_);
  os << ", forces ";
  one(forces_);
  return os.str();
}

void GridGather::launchTiled(const Plan& pl, ConstStateView src, StateView dst, GridDims g, int k0,
                             int k1, const SphParams& p, BadFlags* bad, int call, cudaStream_t s) {
  const int ti = kShapes[pl.variant].ti, tj = kShapes[pl.variant].tj;
  const long long tiles = (long long)((g.nx + ti - 1) / ti) * ((g.ny + tj - 1) / tj);
  const int nk = k1 - k0;
  // About one block per resident slot: chunks of k as long as that allows.
  const long long slots = (long long)dev_.smCount * pl.blocksPerSm;
  const int zChunks = int(std::max<long long>(1, std::min<long long>(nk, (slots + tiles - 1) / tiles)));
  const int kChunk = (nk + zChunks - 1) / zChunks;
  const dim3 grid(unsigned((g.nx + ti - 1) / ti), unsigned((g.ny + tj - 1) / tj), unsigned((nk + kChunk - 1) / kChunk));
  const TiledStencil st{entries_.get(), runs_.get(), nStencil_, nRuns_, hx_, hy_, hz_};
  if (pl.kind == kDensityKind)
    launchTiledKind<kDensityKind>(pl.variant, grid, pl.smem, s, src, dst, g, k0, k1, kChunk, st, p, bad, call);
  else if (pl.kind == kForcesShared)
    launchTiledKind<kForcesShared>(pl.variant, grid, pl.smem, s, src, dst, g, k0, k1, kChunk, st, p, bad, call);
  else
    launchTiledKind<kForcesGlobalVel>(pl.variant, grid, pl.smem, s, src, dst, g, k0, k1, kChunk, st, p, bad, call);
}

void GridGather::density(ConstStateView src, StateView dst, GridDims g, int k0, int k1, const SphParams& p,
                         cudaStream_t s) {
  if (k1 <= k0 || g.nx <= 0 || g.ny <= 0) return;
  if (density_.variant >= 0) return launchTiled(density_, src, dst, g, k0, k1, p, nullptr, 0, s);
  const std::size_t cells = std::size_t(g.nx) * g.ny * std::size_t(k1 - k0);
  densityDirect<<<blocksFor(cells, kDirectThreads), kDirectThreads, nStencil_ * sizeof(CellOffset), s>>>(
      src, dst, g, offsets_.get(), nStencil_, k0, k1, p);
  NGRID_CUDA_CHECK_LAUNCH("densityDirect");
}

void GridGather::forces(ConstStateView src, StateView dst, GridDims g, int k0, int k1, const SphParams& p,
                        BadFlags* bad, int call, cudaStream_t s) {
  if (k1 <= k0 || g.nx <= 0 || g.ny <= 0) return;
  if (forces_.variant >= 0) return launchTiled(forces_, src, dst, g, k0, k1, p, bad, call, s);
  const std::size_t cells = std::size_t(g.nx) * g.ny * std::size_t(k1 - k0);
  forcesDirect<<<blocksFor(cells, kDirectThreads), kDirectThreads, nStencil_ * sizeof(CellOffset), s>>>(
      src, dst, g, offsets_.get(), nStencil_, k0, k1, p, bad, call);
  NGRID_CUDA_CHECK_LAUNCH("forcesDirect");
}

}  // namespace ngrid::cuda
