// The pair list's candidates searched a warp at a time (gpu.list_build = "warp", the default again since
// 2026-12-24's eighth session: its search 0.333 against 0.403 ms a step at 1.19M on an H100, see
// bench/race/README.md "Latest"): the
// 32 cells of a list group share one search. Their particles' bounding box queries the bins once;
// each entry near the box is read once, its real cells' particles loaded by one lane each (the cells
// of 32 / bx entries at once) and handed to every lane by shuffles, and each lane keeps those closer than the list's reach. The
// thread-a-cell search (forEachListCandidate, kernels/pair_list.hpp) instead reads the entries and
// particles of its window once per cell, about 360 gathers a cell at the DualSPHysics dam break.
//
// Each lane keeps exactly what forEachListCandidate keeps, in the same order: the warp's window
// holds each lane's window (the bins are monotone in the coordinates), a lane takes an entry only
// where its own window would have visited it, the entries and cells come in the same order (bins
// by z, y, then the entries of a row of bins, cells in mask order), and a neighbour passes the same
// id and distance tests. What the warp filters beyond (entries and particles far from its box)
// lies beyond every lane's reach: a point's distance to a box never exceeds its distance to a point
// in it (exact_search.hpp's boxDistance2).
//
// Lanes of one grid row share a box (a warp of 32 consecutive cells may end one row and begin the
// next, far apart: each row then searches in turn). Every lane of the warp must call it.
#pragma once
#include <cstddef>
#include <cstdint>

#include "kernels/exact_search.hpp"
#include "kernels/pair_list.hpp"
#include "kernels/wcsph_math.hpp"

namespace ngrid::cuda {

constexpr unsigned kWarpAll = 0xffffffffu;

__device__ inline float warpMin(float v) {
  for (int o = 16; o; o >>= 1) v = fminf(v, __shfl_xor_sync(kWarpAll, v, o));
  return v;
}
__device__ inline float warpMax(float v) {
  for (int o = 16; o; o >>= 1) v = fmaxf(v, __shfl_xor_sync(kWarpAll, v, o));
  return v;
}

// The box of the lanes where `mine` holds (each lane's pa).
struct WarpBox {
  float lx, ly, lz, hx, hy, hz;
};
__device__ inline WarpBox warpBoxOf(const Vec4& pa, bool mine) {
  const float inf = __int_as_float(0x7f800000);
  return {warpMin(mine ? pa.x : inf), warpMin(mine ? pa.y : inf), warpMin(mine ? pa.z : inf),
          warpMax(mine ? pa.x : -inf), warpMax(mine ? pa.y : -inf), warpMax(mine ? pa.z : -inf)};
}
__device__ inline float boxDistance2(const WarpBox& q, const SearchEntry& e) {
  return ngrid::boxDistance2(q.lx, q.ly, q.lz, q.hx, q.hy, q.hz, e);
}

// One lane's hold on the warp's search: its particle, its window, and its count.
struct ListLane {
  Vec4 pa{};
  std::size_t c = 0;
  bool boundary = false;
  BinWindow own{};
  std::uint32_t n = 0;
};

// The entries of the bins [x0, x1] of row (y, z) near the segment's box, each offered in order. The
// near entries' cells are loaded 32 / bx entries at a time (lane slot * bx + t: cell t of the slot-th
// next near entry), so that a warp waits on one load for several entries; the cells within reach of
// the box then go round the warp in lane order, which is the entries' order and each entry's mask
// order, as forEachListCandidate visits them.
template <class Put>
__device__ void offerBinRow(ConstStateView s, const WarpBox& q, const BinWindow& w, int y, int z, bool mine,
                            const ExactSearchSpec& spec, const SearchEntry* entries, const std::uint32_t* binStart,
                            const SphParams& p, ListLane& me, Put& put) {
  const unsigned lane = threadIdx.x & 31u;
  const std::uint32_t e0 = binStart[spec.binIndex(w.x0, y, z)], e1 = binStart[spec.binIndex(w.x1, y, z) + 1];
  // The entries this lane's own search visits in this row (none outside its window).
  std::uint32_t own0 = 0, own1 = 0;
  if (mine && z >= me.own.z0 && z <= me.own.z1 && y >= me.own.y0 && y <= me.own.y1) {
    own0 = binStart[spec.binIndex(me.own.x0, y, z)];
    own1 = binStart[spec.binIndex(me.own.x1, y, z) + 1];
  }
  const unsigned per = unsigned(spec.bx), slots = 32u / per;  // an entry's cells, entries a load
  const unsigned slot = lane / per, t = lane % per;
  for (std::uint32_t base = e0; base < e1; base += 32) {
    const std::uint32_t e = base + lane;
    SearchEntry en{};
    bool near = false;
    if (e < e1) {
      en = entries[e];
      near = boxDistance2(q, en) < spec.reach2;
    }
    const std::uint32_t cell = entryCell(en), masks = entryMasks(en);
    for (unsigned nearby = __ballot_sync(kWarpAll, near); nearby;) {
      // This lane's entry: the slot-th of those left (none past the last).
      unsigned left = nearby;
      for (unsigned k = 0; k < slot && left; ++k) left &= left - 1;
      const bool has = slot < slots && left != 0;
      const int m = has ? __ffs(int(left)) - 1 : 0;
      const std::uint32_t c0 = __shfl_sync(kWarpAll, cell, m), real = __shfl_sync(kWarpAll, masks, m) & 0xffffu;
      for (unsigned k = 0; k < slots && nearby; ++k) nearby &= nearby - 1;  // these entries are taken
      Vec4 pb{};
      std::uint32_t idb = 0;
      bool close = false;
      if (has && ((real >> t) & 1u)) {
        pb = s.posp[c0 + t];
        idb = s.id[c0 + t];
        close = boxDistance2(q, SearchEntry{pb, pb}) < spec.reach2;
      }
      const std::uint32_t em = base + std::uint32_t(m);
      for (unsigned kept = __ballot_sync(kWarpAll, close); kept; kept &= kept - 1) {
        const int from = __ffs(int(kept)) - 1;
        const float bx = __shfl_sync(kWarpAll, pb.x, from), by = __shfl_sync(kWarpAll, pb.y, from);
        const float bz = __shfl_sync(kWarpAll, pb.z, from);
        const std::uint32_t ib = __shfl_sync(kWarpAll, idb, from);
        const std::uint32_t ej = __shfl_sync(kWarpAll, em, from);
        const std::size_t j = std::size_t(__shfl_sync(kWarpAll, c0, from)) + std::size_t(from % int(per));
        // A lane takes an entry only where its own window would have visited it.
        if (!(ej >= own0 && ej < own1) || j == me.c || (me.boundary ? !isFluid(ib, p) : isFiller(ib, p))) continue;
        const float dx = me.pa.x - bx, dy = me.pa.y - by, dz = me.pa.z - bz;
        const float r2 = dx * dx + dy * dy + dz * dz;
        if (r2 < spec.reach2) {
          put(listEntry(j, isBoundary(ib, p)), r2 < p.h2 || !spec.closeFirst);
          ++me.n;
        }
      }
    }
  }
}

// This lane's candidates (cell c, none where !valid), as forEachListCandidate finds them; returns
// how many. nx: the grid's cells per row.
template <class Put>
__device__ std::uint32_t warpListCandidates(ConstStateView s, std::size_t c, bool valid, std::uint32_t nx,
                                            const ExactSearchSpec& spec, const SearchEntry* entries,
                                            const std::uint32_t* binStart, const SphParams& p, Put&& put) {
  ListLane me;
  me.c = c;
  const std::uint32_t id = valid ? s.id[c] : 0u;
  const bool real = valid && !isFiller(id, p);
  if (real) {
    me.pa = s.posp[c];
    me.boundary = isBoundary(id, p);
    me.own = binWindow(spec, me.pa.x, me.pa.y, me.pa.z, me.pa.x, me.pa.y, me.pa.z);
  }
  const unsigned long long row = valid ? (unsigned long long)(c / nx) : ~0ull;
  for (unsigned pending = __ballot_sync(kWarpAll, real); pending;) {
    const unsigned long long segment = __shfl_sync(kWarpAll, row, __ffs(int(pending)) - 1);
    const bool mine = real && row == segment;
    pending &= ~__ballot_sync(kWarpAll, mine);
    const WarpBox q = warpBoxOf(me.pa, mine);
    const BinWindow w = binWindow(spec, q.lx, q.ly, q.lz, q.hx, q.hy, q.hz);
    for (int z = w.z0; z <= w.z1; ++z)
      for (int y = w.y0; y <= w.y1; ++y) offerBinRow(s, q, w, y, z, mine, spec, entries, binStart, p, me, put);
  }
  return me.n;
}

}  // namespace ngrid::cuda
