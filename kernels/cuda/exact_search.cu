#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_scan.cuh>

#include <stdexcept>

#include "exact_search.cuh"
#include "scan_total.cuh"
#include "kernels/cell_update.hpp"
#include "kernels/wcsph_cell.hpp"
#include "wcsph_steps.cuh"

namespace ngrid::cuda {
namespace {

constexpr unsigned kBuildThreads = 256;
constexpr unsigned kFull = 0xffffffffu;
// The warp-queued interaction: warps per block. The queues each lane keeps in shared memory (powers
// of two: entries within reach of its particle, neighbours within the support) are template
// parameters, and so is the warp's shape: Rows = 1, 32 consecutive cells of one X row; Rows = 4,
// 8 cells of 4 neighbouring rows. A warp never spans two rows' ends: its cells' box stays compact.
constexpr int kQueueWarps = 4;

__global__ void countEntries(ConstStateView s, GridDims g, std::size_t bricks, ExactSearchSpec spec, SphParams p,
                             std::uint32_t* counts) {
  const std::size_t b = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (b > bricks) return;
  counts[b] = b == bricks ? 0u : std::uint32_t(brickEntries(summarizeBrick(s, g, spec.bx, b, p), spec));
}

__global__ void emitEntries(ConstStateView s, GridDims g, std::size_t bricks, ExactSearchSpec spec, SphParams p,
                            const std::uint32_t* offsets, SearchEntry* out, std::uint32_t* keys, std::uint32_t* vals) {
  const std::size_t b = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (b >= bricks) return;
  const std::uint32_t e0 = offsets[b], e1 = offsets[b + 1];
  if (e1 == e0) return;
  writeBrickEntries(s, g, summarizeBrick(s, g, spec.bx, b, p), b, spec, out + e0);
  for (std::uint32_t e = e0; e < e1; ++e) {
    keys[e] = spec.binOf(out[e].lo);
    vals[e] = e;
  }
}

__global__ void gatherEntries(const SearchEntry* in, const std::uint32_t* order, std::size_t n, SearchEntry* out) {
  const std::size_t t = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (t < n) out[t] = in[order[t]];
}

// The candidates of the particle in cell c of src: the functor of the shared cell updates.
struct ExactNeighboursDev {
  ExactSearchSpec spec;
  const SearchEntry* entries;
  const std::uint32_t* binStart;
  bool fluidOnly;
  template <class Visit>
  __device__ void operator()(const Vec4& pa, Visit&& visit) const {
    forEachExactNeighbour(spec, entries, binStart, pa, fluidOnly, visit);
  }
};

__global__ void interactDirect(ConstStateView src, Vec4* res, std::size_t c0, std::size_t c1, ExactSearchSpec spec,
                               const SearchEntry* entries, const std::uint32_t* binStart, SphParams p,
                               unsigned* maxima) {
  __shared__ float scratch[kMaximaScratchFloats];
  const std::size_t c = c0 + std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  StepMaxima m;
  if (c < c1)
    interactionCell(src, res, c, p, m, ExactNeighboursDev{spec, entries, binStart, isBoundary(src.id[c], p)});
  blockMaxima(m, scratch, maxima);
}

__global__ void densityDirect(ConstStateView src, StateView dst, std::size_t c0, std::size_t c1, ExactSearchSpec spec,
                              const SearchEntry* entries, const std::uint32_t* binStart, SphParams p) {
  const std::size_t c = c0 + std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (c < c1) densityCell(src, dst, c, p, ExactNeighboursDev{spec, entries, binStart, false});
}

__global__ void forcesDirect(ConstStateView src, StateView dst, std::size_t c0, std::size_t c1, ExactSearchSpec spec,
                             const SearchEntry* entries, const std::uint32_t* binStart, SphParams p, BadFlags* bad,
                             int call) {
  const std::size_t c = c0 + std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (c < c1 && !forcesCell(src, dst, c, p, ExactNeighboursDev{spec, entries, binStart, false}))
    markBad(bad, call, (long long)c);
}

__device__ __forceinline__ float warpMin(float v) {
#pragma unroll
  for (int o = 16; o > 0; o >>= 1) v = fminf(v, __shfl_xor_sync(kFull, v, o));
  return v;
}
__device__ __forceinline__ float warpMax(float v) {
#pragma unroll
  for (int o = 16; o > 0; o >>= 1) v = fmaxf(v, __shfl_xor_sync(kFull, v, o));
  return v;
}

// What the warp kernels share. A lane's particle: the cell c of lane `lane` of warp w
// (ExactWarpShape<Rows>, counted from layer k0), its state, and whether it is real and fluid.
struct WarpLane {
  std::size_t c = 0;
  bool inside = false, active = false, fluid = false;
  Vec4 pa{0, 0, 0, 0}, va{0, 0, 0, 0};
  std::uint32_t id = 0xffffffffu;
};
template <int Rows>
__device__ __forceinline__ WarpLane warpLane(ConstStateView src, GridDims g, int k0, std::size_t warps,
                                             std::size_t w, int lane, const SphParams& p) {
  WarpLane a;
  a.inside = w < warps && ExactWarpShape<Rows>::cell(g, k0, w, lane, a.c);
  if (a.inside) {
    a.pa = src.posp[a.c];
    a.va = src.veld[a.c];
    a.id = src.id[a.c];
  }
  a.active = !isFiller(a.id, p);
  a.fluid = isFluid(a.id, p);
  return a;
}

// The box of the warp's particles for which `in` holds (every lane calls it); empty (lo = +inf,
// hi = -inf, at infinite distance from every entry) when it holds for none.
struct WarpBox {
  float lx, ly, lz, hx, hy, hz;
  __device__ float distance2(const SearchEntry& e) const { return boxDistance2(lx, ly, lz, hx, hy, hz, e); }
};
__device__ __forceinline__ WarpBox warpBox(const WarpLane& a, bool in) {
  const float inf = __int_as_float(0x7f800000);
  return {warpMin(in ? a.pa.x : inf),  warpMin(in ? a.pa.y : inf),  warpMin(in ? a.pa.z : inf),
          warpMax(in ? a.pa.x : -inf), warpMax(in ? a.pa.y : -inf), warpMax(in ? a.pa.z : -inf)};
}
// The warp's boxes: all its real particles, and its fluid ones. A fluid lane takes every entry within
// reach of it, a boundary lane only those holding fluid; so an entry is of use to the warp when it is
// within reach of the fluid box, or holds fluid and is within reach of the whole box. The second test
// keeps the walls' warps (boundary particles only, spread along a wall above the water: SPHERIC 2)
// from offering every lane the entries of the wall beside them, which none of their lanes can use.
struct WarpBoxes {
  WarpBox all, fluid;
  __device__ bool useful(const SearchEntry& e, float reach2) const {
    return all.distance2(e) < reach2 && ((entryMasks(e) >> 16) != 0 || fluid.distance2(e) < reach2);
  }
};
__device__ __forceinline__ WarpBoxes warpBoxes(const WarpLane& a) {
  return {warpBox(a, a.active), warpBox(a, a.fluid)};
}

// A queued neighbour: its cell, and in the top bit whether it is a boundary particle (the entry's
// masks say so), so that the pair terms need no load of its id: they ask only fluid or boundary,
// and a stand-in id of that kind gives them the same answers (the same bits).
constexpr std::uint32_t kBoundaryBit = 0x80000000u;

// Cell first + t of an entry (fluidMask: the entry's fluid cells) for lane a: queued into the lane's
// ring qp (Ring slots, stride 32, tail t2) when within the support (h2Push, a hair beyond it).
template <int Ring>
__device__ __forceinline__ void queueIfNeighbour(const WarpLane& a, ConstStateView src, std::uint32_t first, int t,
                                                 std::uint32_t fluidMask, float h2Push, std::uint32_t* qp, int& t2) {
  const std::uint32_t j = first + std::uint32_t(t);
  if (j == std::uint32_t(a.c)) return;
  const Vec4 pb = src.posp[j];
  const float dx = a.pa.x - pb.x, dy = a.pa.y - pb.y, dz = a.pa.z - pb.z;
  if (dx * dx + dy * dy + dz * dz < h2Push) {
    qp[(t2 & (Ring - 1)) * 32] = j | (((fluidMask >> t) & 1u) ? 0u : kBoundaryBit);
    ++t2;
  }
}

// The pair terms of lane a with its queued neighbour q.
__device__ __forceinline__ void addQueuedPair(WcsphAccumulator& acc, const WarpLane& a, ConstStateView src,
                                              std::uint32_t q, const SphParams& p) {
  const std::uint32_t j = q & ~kBoundaryBit;
  const Vec4 pb = src.posp[j], vb = src.veld[j];
  const std::uint32_t idb = makeCode((q & kBoundaryBit) ? ParticleKind::Boundary : ParticleKind::Fluid, 0u);
  if (a.fluid) acc.addFluid(a.pa, a.va, pb, vb, idb, p);
  else acc.addBoundary(a.pa, a.va, pb, vb, idb, p);
}

// The WCSPH interaction, a warp per 32 consecutive cells. The warp scans the bins of its cells' box
// once; each entry of use to the warp (WarpBoxes) is offered to every lane, which queues it when within
// reach of its own particle (and, for a boundary lane, when it holds fluid). Queued entries are opened (their cells tested against the support)
// and the neighbours found are queued again; both queues are served a round at a time while every
// active lane has one waiting (or one is nearly full), so that the pair terms run with the warp's
// lanes busy. Each lane adds its neighbours in the order the scan found them: the search's order,
// the CPU's (kernels/cpu_exact.cpp).

template <int EntryQueue, int PairQueue, int Rows>
__global__ void __launch_bounds__(kQueueWarps * 32)
    interactQueued(ConstStateView src, Vec4* res, GridDims g, int k0, std::size_t warps, ExactSearchSpec spec,
                   const SearchEntry* entries, const std::uint32_t* binStart, SphParams p, float h2Push,
                   unsigned* maxima) {
  constexpr int kEntryQueue = EntryQueue, kPairQueue = PairQueue;
  __shared__ std::uint32_t entryQ[kQueueWarps][kEntryQueue][32];
  __shared__ std::uint32_t pairQ[kQueueWarps][kPairQueue][32];
  __shared__ float scratch[kMaximaScratchFloats];
  const int warp = int(threadIdx.x >> 5), lane = int(threadIdx.x & 31u);
  const WarpLane a =
      warpLane<Rows>(src, g, k0, warps, std::size_t(blockIdx.x) * kQueueWarps + std::size_t(warp), lane, p);
  const bool active = a.active, fluid = a.fluid;
  const Vec4& pa = a.pa;
  StepMaxima m;
  WcsphAccumulator acc;
  if (__any_sync(kFull, active)) {
    const WarpBoxes boxes = warpBoxes(a);
    const WarpBox& wb = boxes.all;
    std::uint32_t* qe = &entryQ[warp][0][lane];
    std::uint32_t* qp = &pairQ[warp][0][lane];
    int h1 = 0, t1 = 0, h2 = 0, t2 = 0;
    const int room = kPairQueue - spec.bx;
    // Pairs: a round while every active lane has one, or while some lane has no room for an entry.
    auto servePairs = [&](bool drain) {
      for (;;) {
        const int n2 = t2 - h2;
        bool go;
        if (drain) {
          go = __any_sync(kFull, n2 > 0);
        } else {
          const unsigned least = __reduce_min_sync(kFull, active ? unsigned(n2) : 0xffffffffu);
          go = least > 0 || __any_sync(kFull, n2 > room);
        }
        if (!go) break;
        if (n2 > 0) {
          const std::uint32_t q = qp[(h2 & (kPairQueue - 1)) * 32];
          ++h2;
          addQueuedPair(acc, a, src, q, p);
        }
      }
    };
    // Entries: opened a round at a time, as the pairs.
    auto serveEntries = [&](bool drain) {
      for (;;) {
        const int n1 = t1 - h1;
        bool go;
        if (drain) {
          go = __any_sync(kFull, n1 > 0);
        } else {
          const unsigned least = __reduce_min_sync(kFull, active ? unsigned(n1) : 0xffffffffu);
          go = least > 0 || __any_sync(kFull, n1 >= kEntryQueue);
        }
        if (!go) break;
        servePairs(false);  // room for one entry's cells
        if (n1 > 0) {
          const SearchEntry en = entries[qe[(h1 & (kEntryQueue - 1)) * 32]];
          ++h1;
          const std::uint32_t first = entryCell(en), masks = entryMasks(en), fluidMask = masks >> 16;
          for (std::uint32_t mk = fluid ? (masks & 0xffffu) : fluidMask; mk; mk &= mk - 1)
            queueIfNeighbour<kPairQueue>(a, src, first, __ffs(int(mk)) - 1, fluidMask, h2Push, qp, t2);
        }
        servePairs(false);
      }
    };

    const BinWindow w = binWindow(spec, wb.lx, wb.ly, wb.lz, wb.hx, wb.hy, wb.hz);
    for (int z = w.z0; z <= w.z1; ++z)
      for (int y = w.y0; y <= w.y1; ++y) {
        const std::uint32_t e0 = binStart[spec.binIndex(w.x0, y, z)], e1 = binStart[spec.binIndex(w.x1, y, z) + 1];
        for (std::uint32_t base = e0; base < e1; base += 32) {
          const std::uint32_t e = base + std::uint32_t(lane);
          SearchEntry en{{0, 0, 0, 0}, {0, 0, 0, 0}};
          bool near = false;
          if (e < e1) {
            en = entries[e];
            near = boxes.useful(en, spec.reach2);
          }
          for (unsigned ballot = __ballot_sync(kFull, near); ballot; ballot &= ballot - 1) {
            const int t = __ffs(int(ballot)) - 1;
            SearchEntry box{{__shfl_sync(kFull, en.lo.x, t), __shfl_sync(kFull, en.lo.y, t),
                             __shfl_sync(kFull, en.lo.z, t), 0.0f},
                            {__shfl_sync(kFull, en.hi.x, t), __shfl_sync(kFull, en.hi.y, t),
                             __shfl_sync(kFull, en.hi.z, t), __shfl_sync(kFull, en.hi.w, t)}};
            // A boundary lane queues only entries that hold fluid (it opens their fluid cells alone).
            if (active && (fluid || (entryMasks(box) >> 16)) &&
                boxDistance2(pa.x, pa.y, pa.z, pa.x, pa.y, pa.z, box) < spec.reach2) {
              qe[(t1 & (kEntryQueue - 1)) * 32] = base + std::uint32_t(t);
              ++t1;
            }
            serveEntries(false);
          }
        }
      }
    serveEntries(true);
    servePairs(true);
  }
  if (a.inside) res[a.c] = finishInteraction(acc, a.va, a.id, p, m);
  blockMaxima(m, scratch, maxima);
}

// The WCSPH interaction, flattened: a warp per 32 cells (ExactWarpShape<Rows>) as interactQueued,
// but a round tests one candidate cell per lane instead of a whole entry, so that lanes whose
// entries hold different numbers of cells stay in step. Each lane keeps its open entry (first cell,
// the cells still to test), a ring of queued entries (first cell, masks) and a ring of neighbours.
// The warp runs, in this order of priority: pair rounds while every active lane has a neighbour
// queued (or one lane's ring is full); runs of cell rounds while every active lane has a cell to test
// (as many as the lanes' room allows), or one lane's entry ring is full; else the next entry of the
// scan within reach of the warp's box, offered to every lane; at the end, partial rounds until every
// queue is empty. Each lane adds its neighbours in the search's order, the CPU's.
// gpu.exact_kernel = "flat", EXPERIMENTAL: written for the source counters of interactQueued
// (2026-12-24, H200, dp 0.00428: the pair terms ran with 14.8 of 32 lanes a round on average, the
// entries' cells with 17.5, because rounds are forced whenever one lane's short queue fills). On the
// card (H200, the day's second session) it equals the CPU bit for bit (tests/gpu/test_gpu_exact.cpp)
// and is slower: 7.29 against 5.10 ms an interaction at dp 0.00428, 2.68 against 1.97 at 0.0068.
template <int EntryQueue, int PairQueue, int Rows>
__global__ void __launch_bounds__(kQueueWarps * 32)
    interactFlat(ConstStateView src, Vec4* res, GridDims g, int k0, std::size_t warps, ExactSearchSpec spec,
                 const SearchEntry* entries, const std::uint32_t* binStart, SphParams p, float h2Push,
                 unsigned* maxima) {
  static_assert((EntryQueue & (EntryQueue - 1)) == 0 && (PairQueue & (PairQueue - 1)) == 0, "rings of 2^n");
  __shared__ std::uint32_t entryQ[kQueueWarps][EntryQueue][2][32];
  __shared__ std::uint32_t pairQ[kQueueWarps][PairQueue][32];
  __shared__ float scratch[kMaximaScratchFloats];
  const int warp = int(threadIdx.x >> 5), lane = int(threadIdx.x & 31u);
  const WarpLane a =
      warpLane<Rows>(src, g, k0, warps, std::size_t(blockIdx.x) * kQueueWarps + std::size_t(warp), lane, p);
  const bool active = a.active, fluid = a.fluid;
  const Vec4& pa = a.pa;
  StepMaxima m;
  WcsphAccumulator acc;
  if (fluid) acc.prime(pa, a.va, p);
  if (__any_sync(kFull, active)) {
    const WarpBoxes boxes = warpBoxes(a);
    const WarpBox& wb = boxes.all;
    std::uint32_t* qe = &entryQ[warp][0][0][lane];
    std::uint32_t* qp = &pairQ[warp][0][lane];
    int h1 = 0, t1 = 0, h2 = 0, t2 = 0;
    // The lane's open entry: its first cell, the cells still to test (mask bits), its fluid cells.
    std::uint32_t curFirst = 0, curMask = 0, curFluid = 0;
    constexpr std::uint32_t kNone = 0xffffffffu;

    auto pairRound = [&]() {
      if (t2 != h2) {
        const std::uint32_t q = qp[(h2 & (PairQueue - 1)) * 32];
        ++h2;
        addQueuedPair(acc, a, src, q, p);
      }
    };
    auto cellRound = [&]() {
      if (curMask == 0 && t1 != h1) {
        const int slot = (h1 & (EntryQueue - 1)) * 64;
        ++h1;
        curFirst = qe[slot];
        const std::uint32_t masks = qe[slot + 32];
        curFluid = masks >> 16;
        curMask = fluid ? (masks & 0xffffu) : curFluid;
      }
      if (curMask) {
        const int t = __ffs(int(curMask)) - 1;
        curMask &= curMask - 1;
        queueIfNeighbour<PairQueue>(a, src, curFirst, t, curFluid, h2Push, qp, t2);
      }
    };

    // The scan's cursor: bins (z, y) of the warp's window, each one range [e, e1) of the entries,
    // read 32 at a time; `near` marks the entries of the chunk within reach of the warp's box.
    const BinWindow bw = binWindow(spec, wb.lx, wb.ly, wb.lz, wb.hx, wb.hy, wb.hz);
    int z = bw.z0, y = bw.y0;
    std::uint32_t base = binStart[spec.binIndex(bw.x0, y, z)], e1 = binStart[spec.binIndex(bw.x1, y, z) + 1];
    SearchEntry en{{0, 0, 0, 0}, {0, 0, 0, 0}};
    unsigned near = 0;
    bool scanning = true;
    for (;;) {
      const int n2 = t2 - h2;
      // Every active lane has `ready` neighbours queued: that many full rounds need no vote between.
      const unsigned ready = __reduce_min_sync(kFull, active ? unsigned(n2) : kNone);
      if (ready > 0) {
        for (unsigned r = 0; r < ready; ++r) pairRound();
        continue;
      }
      if (__any_sync(kFull, n2 >= PairQueue)) {
        pairRound();
        continue;
      }
      const int n1 = t1 - h1;
      const bool avail = curMask != 0 || n1 > 0;
      const bool allAvail = __all_sync(kFull, avail || !active);
      if (allAvail || __any_sync(kFull, n1 >= EntryQueue) || (!scanning && __any_sync(kFull, avail))) {
        // As many cell rounds as every lane has cells for and room to queue their neighbours.
        const unsigned cells = unsigned(__popc(curMask)) + (n1 > 0 ? 1u : 0u);
        const unsigned room = unsigned(PairQueue - n2);
        const unsigned least = __reduce_min_sync(kFull, (active && avail) ? min(cells, room) : kNone);
        const unsigned runs = least == kNone ? 1u : max(1u, min(least, 16u));
        for (unsigned r = 0; r < runs; ++r) cellRound();
        continue;
      }
      if (scanning) {
        if (near == 0) {
          // The next chunk of the scan, or the next row of bins.
          while (base >= e1) {
            if (++y > bw.y1) {
              y = bw.y0;
              if (++z > bw.z1) break;
            }
            base = binStart[spec.binIndex(bw.x0, y, z)];
            e1 = binStart[spec.binIndex(bw.x1, y, z) + 1];
          }
          if (z > bw.z1) {
            scanning = false;
            continue;
          }
          const std::uint32_t me = base + std::uint32_t(lane);
          bool ok = false;
          if (me < e1) {
            en = entries[me];
            ok = boxes.useful(en, spec.reach2);
          }
          near = __ballot_sync(kFull, ok);
          base += 32;
          continue;
        }
        // The chunk's entries within reach of the warp's box, offered to every lane, as many as every
        // lane's entry ring has room for.
        const unsigned room1 = __reduce_min_sync(kFull, active ? unsigned(EntryQueue - n1) : kNone);
        for (unsigned r = 0; r < room1 && near; ++r) {
          const int t = __ffs(int(near)) - 1;
          near &= near - 1;
          SearchEntry box{{__shfl_sync(kFull, en.lo.x, t), __shfl_sync(kFull, en.lo.y, t),
                           __shfl_sync(kFull, en.lo.z, t), __shfl_sync(kFull, en.lo.w, t)},
                          {__shfl_sync(kFull, en.hi.x, t), __shfl_sync(kFull, en.hi.y, t),
                           __shfl_sync(kFull, en.hi.z, t), __shfl_sync(kFull, en.hi.w, t)}};
          const std::uint32_t masks = entryMasks(box);
          if (active && (fluid || (masks >> 16)) &&
              boxDistance2(pa.x, pa.y, pa.z, pa.x, pa.y, pa.z, box) < spec.reach2) {
            const int slot = (t1 & (EntryQueue - 1)) * 64;
            qe[slot] = entryCell(box);
            qe[slot + 32] = masks;
            ++t1;
          }
        }
        continue;
      }
      if (!__any_sync(kFull, n2 > 0)) break;
      pairRound();
    }
  }
  if (a.inside) res[a.c] = finishInteraction(acc, a.va, a.id, p, m);
  blockMaxima(m, scratch, maxima);
}

// A warp kernel over the cells of layers [k0, k1), warps of ExactWarpShape<Rows>.
using WarpKernel = void (*)(ConstStateView, Vec4*, GridDims, int, std::size_t, ExactSearchSpec, const SearchEntry*,
                            const std::uint32_t*, SphParams, float, unsigned*);
template <int Rows>
void launchWarps(WarpKernel kernel, const char* name, ConstStateView src, Vec4* res, GridDims g, int k0, int k1,
                 const ExactSearchSpec& spec, const SearchEntry* entries, const std::uint32_t* binStart,
                 const SphParams& p, float h2Push, unsigned* maxima, cudaStream_t st) {
  const std::size_t warps = ExactWarpShape<Rows>::perLayer(g) * std::size_t(k1 - k0);
  const unsigned blocks = unsigned((warps + kQueueWarps - 1) / kQueueWarps);
  kernel<<<blocks, kQueueWarps * 32, 0, st>>>(src, res, g, k0, warps, spec, entries, binStart, p, h2Push, maxima);
  checkCuda(cudaGetLastError(), name, __FILE__, __LINE__);
}

}  // namespace

void ExactGather::configure(const DeviceInfo& dev, const std::string& gather, const std::string& kernel) {
  dev_ = dev;
  tiled_ = gather != "direct";
  if (gather == "tiled") variant_ = Variant::Block;
  else if (gather == "tiled1") variant_ = Variant::RowLarge;
  else if (gather == "tiled4") variant_ = Variant::Row;
  else if (gather != "direct")
    throw std::invalid_argument("gpu.gather must be tiled, tiled1, tiled4 or direct, got \"" + gather + "\"");
  if (kernel != "queued" && kernel != "flat")
    throw std::invalid_argument("gpu.exact_kernel must be queued or flat, got \"" + kernel + "\"");
  flat_ = kernel == "flat";
}

void ExactGather::reserve(std::size_t bricks, std::size_t entries) {
  if (offsets_.size() < bricks + 1) {
    offsets_.allocate(bricks + 1, "exact grid: brick entry offsets");
    counts_.allocate(bricks + 1, "exact grid: brick entry counts");
    std::size_t bytes = 0;
    NGRID_CUDA_CHECK(cub::DeviceScan::ExclusiveSum(nullptr, bytes, counts_.get(), offsets_.get(), int(bricks + 1)));
    scanTemp_.allocate(std::max<std::size_t>(bytes, 1), "exact grid: scan scratch");
  }
  if (unsorted_.size() < entries) {
    const std::size_t cap = entries + entries / 4 + 1024;  // room to grow without reallocating every step
    unsorted_.allocate(cap, "exact grid: entries");
    sorted_.allocate(cap, "exact grid: sorted entries");
    keys_.allocate(cap, "exact grid: entry bins");
    keysAlt_.allocate(cap, "exact grid: entry bins");
    vals_.allocate(cap, "exact grid: entry order");
    valsAlt_.allocate(cap, "exact grid: entry order");
    sortFor_ = 0;
  }
  const std::uint32_t bins = spec_.bins();
  if (binStart_.size() < std::size_t(bins) + 1) binStart_.allocate(std::size_t(bins) + 1, "exact grid: bin starts");
  int bits = 1;
  while (bits < 32 && (std::uint64_t(1) << bits) < bins) ++bits;
  if (sortFor_ < entries || sortBits_ != bits) {
    cub::DoubleBuffer<std::uint32_t> k(keys_.get(), keysAlt_.get()), v(vals_.get(), valsAlt_.get());
    std::size_t bytes = 0;
    NGRID_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(nullptr, bytes, k, v, int(unsorted_.size()), 0, bits));
    sortTemp_.allocate(std::max<std::size_t>(bytes, 1), "exact grid: sort scratch");
    sortFor_ = unsorted_.size();
    sortBits_ = bits;
  }
}

void ExactGather::build(ConstStateView s, GridDims g, const SphParams& p, cudaStream_t st) {
  const std::size_t bricks = std::size_t(bricksPerRow(g, spec_.bx)) * std::size_t(g.ny) * std::size_t(g.nz);
  if (g.cells() >= (std::size_t(1) << 31))
    throw std::runtime_error("CUDA exact grid: " + std::to_string(g.cells()) + " cells exceed the queues' 2^31 limit");
  if (bricks + 1 > std::size_t(INT32_MAX))
    throw std::runtime_error("CUDA exact grid: " + std::to_string(bricks) + " bricks exceed the scan's limit");
  reserve(bricks, 0);
  countEntries<<<blocksFor(bricks + 1, kBuildThreads), kBuildThreads, 0, st>>>(s, g, bricks, spec_, p, counts_.get());
  NGRID_CUDA_CHECK_LAUNCH("countEntries");
  const std::uint32_t total = scanWithTotal(scanTemp_, counts_.get(), offsets_.get(), bricks + 1, st);
  entries_ = total;
  reserve(bricks, total);
  if (total) {
    emitEntries<<<blocksFor(bricks, kBuildThreads), kBuildThreads, 0, st>>>(s, g, bricks, spec_, p, offsets_.get(),
                                                                            unsorted_.get(), keys_.get(), vals_.get());
    NGRID_CUDA_CHECK_LAUNCH("emitEntries");
    cub::DoubleBuffer<std::uint32_t> k(keys_.get(), keysAlt_.get()), v(vals_.get(), valsAlt_.get());
    std::size_t sb = sortTemp_.size();
    NGRID_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(sortTemp_.get(), sb, k, v, int(total), 0, sortBits_, st));
    gatherEntries<<<blocksFor(total, kBuildThreads), kBuildThreads, 0, st>>>(unsorted_.get(), v.Current(), total,
                                                                             sorted_.get());
    NGRID_CUDA_CHECK_LAUNCH("gatherEntries");
    sortedKeys_ = k.Current();
  }
  const std::uint32_t bins = spec_.bins();
  sortedKeyStarts(total ? sortedKeys_ : keys_.get(), total, bins, binStart_.get(), st);
}

void ExactGather::interact(ConstStateView src, Vec4* res, GridDims g, int k0, int k1, const SphParams& p,
                           unsigned* maxima, cudaStream_t st) {
  const std::size_t layer = std::size_t(g.nx) * std::size_t(g.ny);
  const std::size_t c0 = layer * std::size_t(k0), c1 = layer * std::size_t(k1);
  if (c1 <= c0) return;
  if (!tiled_) {
    interactDirect<<<blocksFor(c1 - c0, 128), 128, 0, st>>>(src, res, c0, c1, spec_, sorted_.get(), binStart_.get(),
                                                            p, maxima);
    NGRID_CUDA_CHECK_LAUNCH("interactDirect (exact grid)");
    return;
  }
  // Neighbours are queued a hair beyond the support, so that no rounding of the test here (the fast
  // build contracts to FMA) drops a pair that the pair term's own test keeps.
  const float h2Push = p.h2 * (1.0f + 1e-4f);
  const SearchEntry* e = sorted_.get();
  const std::uint32_t* b = binStart_.get();
  switch (variant_) {
    case Variant::RowLarge:
      return launchWarps<1>(interactQueued<16, 32, 1>, "launch of interactQueued (exact grid)", src, res, g, k0, k1,
                            spec_, e, b, p, h2Push, maxima, st);
    case Variant::Block:
      if (flat_)
        return launchWarps<4>(interactFlat<16, 32, 4>, "launch of interactFlat (exact grid)", src, res, g, k0, k1,
                              spec_, e, b, p, h2Push, maxima, st);
      return launchWarps<4>(interactQueued<8, 16, 4>, "launch of interactQueued (exact grid)", src, res, g, k0, k1,
                            spec_, e, b, p, h2Push, maxima, st);
    default:
      return launchWarps<1>(interactQueued<8, 16, 1>, "launch of interactQueued (exact grid)", src, res, g, k0, k1,
                            spec_, e, b, p, h2Push, maxima, st);
  }
}

void ExactGather::density(ConstStateView src, StateView dst, GridDims g, int k0, int k1, const SphParams& p,
                          cudaStream_t st) {
  const std::size_t layer = std::size_t(g.nx) * std::size_t(g.ny);
  const std::size_t c0 = layer * std::size_t(k0), c1 = layer * std::size_t(k1);
  if (c1 <= c0) return;
  densityDirect<<<blocksFor(c1 - c0, 128), 128, 0, st>>>(src, dst, c0, c1, spec_, sorted_.get(), binStart_.get(), p);
  NGRID_CUDA_CHECK_LAUNCH("densityDirect (exact grid)");
}

void ExactGather::forces(ConstStateView src, StateView dst, GridDims g, int k0, int k1, const SphParams& p,
                         BadFlags* bad, int call, cudaStream_t st) {
  const std::size_t layer = std::size_t(g.nx) * std::size_t(g.ny);
  const std::size_t c0 = layer * std::size_t(k0), c1 = layer * std::size_t(k1);
  if (c1 <= c0) return;
  forcesDirect<<<blocksFor(c1 - c0, 128), 128, 0, st>>>(src, dst, c0, c1, spec_, sorted_.get(), binStart_.get(), p,
                                                        bad, call);
  NGRID_CUDA_CHECK_LAUNCH("forcesDirect (exact grid)");
}

std::size_t ExactGather::deviceBytes() const {
  return offsets_.bytes() + counts_.bytes() + unsorted_.bytes() + sorted_.bytes() + keys_.bytes() + keysAlt_.bytes() + vals_.bytes() +
         valsAlt_.bytes() + binStart_.bytes() + scanTemp_.bytes() + sortTemp_.bytes();
}

}  // namespace ngrid::cuda
