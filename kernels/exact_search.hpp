// The exact neighbourhood grid (run.neighbors = "grid"): the grid's bricks as bounding-boxed clusters,
// searched exactly. Shared by the CPU loops and the CUDA kernels.
//
// A brick is bx consecutive cells of one X row of the grid (rows are sorted by x, so a brick is a
// compact cluster of particles). Each step every brick with a real particle becomes an entry: the
// bounding box of its real particles and two masks (its real cells, its fluid cells). A brick whose
// box is wider than maxExtent on some axis (a splash mixed into it) is split into one entry per real
// cell instead. Entries are binned by the low corner of their box into a uniform grid of bins that
// covers the scene's box (positions outside it fall into the border bins). A query box (one
// particle, or a group of them) visits the bins from lo - (reach + maxExtent) to hi + reach on every
// axis, which holds the low corner of every entry within reach of it, and keeps the entries whose
// box is within reach of the query box. So every pair closer than the support is visited, whatever
// the grid's order: the order only decides how tight the boxes are, that is the cost.
//
// Visiting order, the same on every backend and rank count: bins by (z, y, x) ascending, the entries
// of a bin in the order the bricks were generated (brick index, then cell), the cells of an entry in
// mask order. The bins along x of one (y, z) are one contiguous range of the sorted entries.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "hd.hpp"
#include "particle_code.hpp"
#include "particle_state.hpp"
#include "sph_params.hpp"

namespace ngrid {

// The most cells a brick may hold (its masks are 16 bits each).
constexpr int kMaxBrickCells = 16;

struct ExactSearchSpec {
  float lo[3] = {0, 0, 0};    // m: the bins' origin
  float invBin = 0;           // 1 / the bin size (1/m)
  int nb[3] = {1, 1, 1};      // bins per axis
  int bx = 8;                 // cells per brick along x
  float reach2 = 0;           // m^2: the culling radius squared (the support, with a margin for rounding)
  float below[3] = {0, 0, 0}; // m: the window below a query box: reach + maxExtent, with the margin
  float above = 0;            // m: the window above a query box: reach, with the margin
  float maxExtent[3] = {0, 0, 0};  // m: the widest box an entry of a whole brick may have per axis
  bool closeFirst = false;    // a pair list's order (grid.list_close_first, kernels/pair_list.hpp ListWriter)

  NGRID_HD std::uint32_t bins() const { return std::uint32_t(nb[0]) * std::uint32_t(nb[1]) * std::uint32_t(nb[2]); }
  // The bin of coordinate x on axis a: monotone in x, anything outside (and +inf) clamped to a border.
  NGRID_HD int axisBin(float x, int a) const {
    const float t = (x - lo[a]) * invBin;
    if (!(t >= 0.0f)) return t < 0.0f ? 0 : nb[a] - 1;
    return t >= float(nb[a]) ? nb[a] - 1 : int(t);
  }
  NGRID_HD std::uint32_t binIndex(int x, int y, int z) const {
    return std::uint32_t(x) + std::uint32_t(nb[0]) * (std::uint32_t(y) + std::uint32_t(nb[1]) * std::uint32_t(z));
  }
  NGRID_HD std::uint32_t binOf(const Vec4& p) const { return binIndex(axisBin(p.x, 0), axisBin(p.y, 1), axisBin(p.z, 2)); }
};

// One entry: the box of its particles (lo.xyz, hi.xyz), its first cell (lo.w, the bits of a uint32)
// and its masks (hi.w, the bits of a uint32: bit t of the low half for cell first + t when real,
// of the high half when fluid).
struct SearchEntry {
  Vec4 lo, hi;
};

NGRID_HD float bitsToFloat(std::uint32_t u) {
#if defined(__CUDA_ARCH__)
  return __uint_as_float(u);
#else
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
#endif
}
NGRID_HD std::uint32_t floatToBits(float f) {
#if defined(__CUDA_ARCH__)
  return __float_as_uint(f);
#else
  std::uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
#endif
}
NGRID_HD std::uint32_t entryCell(const SearchEntry& e) { return floatToBits(e.lo.w); }
NGRID_HD std::uint32_t entryMasks(const SearchEntry& e) { return floatToBits(e.hi.w); }

// The squared distance between two boxes (0 when they overlap); for a point and the box of a
// particle set it never exceeds the squared distance to any of them, in floating point too
// (each gap is at most the coordinate difference, and rounding is monotone).
NGRID_HD float axisGap(float qlo, float qhi, float elo, float ehi) {
  return elo > qhi ? elo - qhi : (qlo > ehi ? qlo - ehi : 0.0f);
}
NGRID_HD float boxDistance2(float qlx, float qly, float qlz, float qhx, float qhy, float qhz, const SearchEntry& e) {
  const float gx = axisGap(qlx, qhx, e.lo.x, e.hi.x);
  const float gy = axisGap(qly, qhy, e.lo.y, e.hi.y);
  const float gz = axisGap(qlz, qhz, e.lo.z, e.hi.z);
  return gx * gx + gy * gy + gz * gz;
}

// What a brick holds: the box of its real particles and its masks (both 0 when it holds none).
struct BrickSummary {
  Vec4 lo, hi;
  std::uint32_t real = 0, fluid = 0;
};

// Bricks of a grid: bricksPerRow() along each row, rows in the grid's (j, k) order.
NGRID_HD int bricksPerRow(GridDims g, int bx) { return (g.nx + bx - 1) / bx; }
NGRID_HD std::size_t brickFirstCell(GridDims g, int bx, std::size_t brick) {
  const std::size_t per = std::size_t(bricksPerRow(g, bx));
  return (brick / per) * std::size_t(g.nx) + (brick % per) * std::size_t(bx);
}
NGRID_HD int brickCells(GridDims g, int bx, std::size_t brick) {
  const int i0 = int(brick % std::size_t(bricksPerRow(g, bx))) * bx;
  return g.nx - i0 < bx ? g.nx - i0 : bx;
}

NGRID_HD BrickSummary summarizeBrick(ConstStateView s, GridDims g, int bx, std::size_t brick, const SphParams& p) {
  BrickSummary b;
  const std::size_t c0 = brickFirstCell(g, bx, brick);
  const int n = brickCells(g, bx, brick);
  for (int t = 0; t < n; ++t) {
    const std::uint32_t id = s.id[c0 + t];
    if (isFiller(id, p)) continue;
    const Vec4 q = s.posp[c0 + t];
    if (!b.real) {
      b.lo = q;
      b.hi = q;
    } else {
      b.lo.x = q.x < b.lo.x ? q.x : b.lo.x;
      b.lo.y = q.y < b.lo.y ? q.y : b.lo.y;
      b.lo.z = q.z < b.lo.z ? q.z : b.lo.z;
      b.hi.x = q.x > b.hi.x ? q.x : b.hi.x;
      b.hi.y = q.y > b.hi.y ? q.y : b.hi.y;
      b.hi.z = q.z > b.hi.z ? q.z : b.hi.z;
    }
    b.real |= 1u << t;
    if (isFluid(id, p)) b.fluid |= 1u << t;
  }
  return b;
}

// Whether the brick's box fits the bins' assumption (else it is split into its cells).
NGRID_HD bool brickFits(const BrickSummary& b, const ExactSearchSpec& s) {
  return b.hi.x - b.lo.x <= s.maxExtent[0] && b.hi.y - b.lo.y <= s.maxExtent[1] && b.hi.z - b.lo.z <= s.maxExtent[2];
}

NGRID_HD int popcount16(std::uint32_t m) {
  int n = 0;
  for (; m; m &= m - 1) ++n;
  return n;
}

// How many entries a brick makes.
NGRID_HD int brickEntries(const BrickSummary& b, const ExactSearchSpec& s) {
  if (!b.real) return 0;
  return brickFits(b, s) ? 1 : popcount16(b.real);
}

// The entries of a brick, into out[0 .. brickEntries): the whole brick, or each real cell alone.
NGRID_HD void writeBrickEntries(ConstStateView st, GridDims g, const BrickSummary& b, std::size_t brick,
                                const ExactSearchSpec& s, SearchEntry* out) {
  const std::uint32_t c0 = std::uint32_t(brickFirstCell(g, s.bx, brick));
  if (brickFits(b, s)) {
    out[0].lo = {b.lo.x, b.lo.y, b.lo.z, bitsToFloat(c0)};
    out[0].hi = {b.hi.x, b.hi.y, b.hi.z, bitsToFloat(b.real | (b.fluid << 16))};
    return;
  }
  int e = 0;
  for (int t = 0; t < kMaxBrickCells; ++t) {
    if (!((b.real >> t) & 1u)) continue;
    const Vec4 q = st.posp[c0 + t];
    const std::uint32_t masks = 1u | (((b.fluid >> t) & 1u) << 16);
    out[e].lo = {q.x, q.y, q.z, bitsToFloat(c0 + std::uint32_t(t))};
    out[e].hi = {q.x, q.y, q.z, bitsToFloat(masks)};
    ++e;
  }
}

// The cells of the CUDA interaction's warps (kernels/cuda/exact_search.cu): Rows rows of 32 / Rows
// consecutive cells each; a warp never spans a row's end. Counted from layer k0, warp w's lane `lane`
// holds cell c, or none where it lies beyond the row's end or the layer's last row.
template <int Rows>
struct ExactWarpShape {
  static constexpr int kWidth = 32 / Rows;  // cells along X
  NGRID_HD static std::size_t perLayer(GridDims g) {
    return std::size_t((g.nx + kWidth - 1) / kWidth) * std::size_t((g.ny + Rows - 1) / Rows);
  }
  NGRID_HD static bool cell(GridDims g, int k0, std::size_t w, int lane, std::size_t& c) {
    const std::size_t xs = std::size_t((g.nx + kWidth - 1) / kWidth), ys = std::size_t((g.ny + Rows - 1) / Rows);
    const std::size_t k = std::size_t(k0) + w / (xs * ys), rest = w % (xs * ys);
    const int i = int(rest % xs) * kWidth + lane % kWidth, j = int(rest / xs) * Rows + lane / kWidth;
    if (i >= g.nx || j >= g.ny) return false;
    c = g.index(i, j, int(k));
    return true;
  }
};

// The bins a query box [ql, qh] visits: x in [x0, x1] for each (y, z) in [y0, y1] x [z0, z1].
struct BinWindow {
  int x0, x1, y0, y1, z0, z1;
};
NGRID_HD BinWindow binWindow(const ExactSearchSpec& s, float qlx, float qly, float qlz, float qhx, float qhy,
                             float qhz) {
  return {s.axisBin(qlx - s.below[0], 0), s.axisBin(qhx + s.above, 0), s.axisBin(qly - s.below[1], 1),
          s.axisBin(qhy + s.above, 1),    s.axisBin(qlz - s.below[2], 2), s.axisBin(qhz + s.above, 2)};
}

// Calls visit(cell) for every cell of every entry within reach of the query box, in the search's
// order; fluidOnly: only the entries' fluid cells (a boundary particle interacts with fluid only).
// binStart has bins() + 1 entries: the entries of bin b are [binStart[b], binStart[b + 1]).
template <class Visit>
NGRID_HD void forEachExactCandidate(const ExactSearchSpec& s, const SearchEntry* entries, const std::uint32_t* binStart,
                                    float qlx, float qly, float qlz, float qhx, float qhy, float qhz, bool fluidOnly,
                                    Visit&& visit) {
  const BinWindow w = binWindow(s, qlx, qly, qlz, qhx, qhy, qhz);
  for (int z = w.z0; z <= w.z1; ++z)
    for (int y = w.y0; y <= w.y1; ++y) {
      const std::uint32_t e0 = binStart[s.binIndex(w.x0, y, z)], e1 = binStart[s.binIndex(w.x1, y, z) + 1];
      for (std::uint32_t e = e0; e < e1; ++e) {
        const SearchEntry en = entries[e];
        if (!(boxDistance2(qlx, qly, qlz, qhx, qhy, qhz, en) < s.reach2)) continue;
        const std::uint32_t c0 = entryCell(en), masks = entryMasks(en);
        std::uint32_t m = fluidOnly ? masks >> 16 : masks & 0xffffu;
        for (; m; m &= m - 1) {
          int t = 0;
          while (!((m >> t) & 1u)) ++t;
          visit(std::size_t(c0) + std::size_t(t));
        }
      }
    }
}

// The candidates of the particle at pa (fluidOnly for a boundary particle).
template <class Visit>
NGRID_HD void forEachExactNeighbour(const ExactSearchSpec& s, const SearchEntry* entries, const std::uint32_t* binStart,
                                    const Vec4& pa, bool fluidOnly, Visit&& visit) {
  forEachExactCandidate(s, entries, binStart, pa.x, pa.y, pa.z, pa.x, pa.y, pa.z, fluidOnly, visit);
}

}  // namespace ngrid
