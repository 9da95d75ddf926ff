// The exact grid's buffered pair list (grid.list_skin > 0), shared by the CPU loops and the CUDA
// kernels: each particle's candidates closer than the support times (1 + skin), found by the exact
// search (kernels/exact_search.hpp) in its order, kept for the steps that follow.
//
// Why it stays exact (Verlet 1967's neighbour list with a buffer; GROMACS' nbnxm calls the listed
// radius rlist): a pair closer than the support now was closer than support + d_a + d_b when the
// list was built, d the particles' displacements since. So while no particle has moved more than
// skin * support / 2, the list holds every pair the interaction must evaluate; the pair terms keep
// only those within the support, with their own test. The solver checks the largest displacement
// before every interaction (pairListHolds) and builds the list anew, after a sort, when it fails.
// Between builds the grid is not sorted: a particle keeps its cell, so a cell index names the same
// particle at every step of the list's life.
//
// Layout, the same on both backends: the list covers the cells [first, first + cells) (the owned
// layers); they are taken in groups of 32 consecutive cells, and candidate k of cell c, i = c - first,
// lies at start[i / 32] + 32 k + i % 32 (a warp's 32 threads read 32 consecutive words). A group
// holds 32 times its longest list; count[i] says how many of its slots cell c uses. An entry is the
// neighbour's cell, with kListBoundary set when it holds a boundary particle: the walk needs no id.
// Only particles are listed (a filler, a void cell or an excluded particle never is: none becomes
// a particle again, and an exclusion renews the list), so the walk tests no id either.
// Order, the same on both backends: the search's (grid.list_close_first = false, the default), or a
// cell's candidates within the support at the build first, then the skin's, each in the search's order
// (ListWriter), so that a warp's lanes reach their skin candidates at about the same step and pass
// over the pair terms together. The latter measured slower on an H100 (2026-12-24: the walk 1% to 4%
// faster at 326k and 1.19M particles, 4% slower at 10.8M, the build 17% to 22% slower).
#pragma once
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "exact_search.hpp"
#include "hd.hpp"
#include "particle_state.hpp"
#include "sph_params.hpp"
#include "wcsph_cell.hpp"
#include "wcsph_math.hpp"

namespace ngrid {

constexpr int kListGroup = 32;
constexpr std::uint32_t kListBoundary = 0x80000000u;  // an entry's flag: the neighbour is a boundary particle
constexpr std::uint32_t kListCell = 0x7fffffffu;      // an entry's cell
// The most cells a list can name (the flag takes an entry's top bit).
constexpr std::size_t kListMaxCells = std::size_t(kListCell) + 1;

// Refuses a grid of more cells than an entry can name (both backends' builds).
inline void requireListFits(const GridDims& g, const char* who) {
  if (g.cells() > kListMaxCells)
    throw std::invalid_argument(std::string(who) + ": the grid's " + std::to_string(g.cells()) +
                                " cells exceed the list's " + std::to_string(kListMaxCells) +
                                " (set grid.list_skin = 0, or use more ranks)");
}

NGRID_HD std::uint32_t listEntry(std::size_t cell, bool boundary) {
  return std::uint32_t(cell) | (boundary ? kListBoundary : 0u);
}

// What the last build of a list made: its candidates and the bytes the list holds.
struct PairListStats {
  long long candidates = 0;
  std::size_t bytes = 0;
  long long relocations = 0;  // one-pass builds (CUDA) that moved overflowing groups and filled them again
  long long innerCandidates = 0;  // the inner list's, at its last prune (0 without one)
};

// Whether a list built with skin `skin` (a fraction of the support) still holds every pair within
// the support after the particles moved at most sqrt(maxDisplacement2) since: 2 d < skin support,
// less a thousandth for the rounding of the displacements and of the list's own test.
NGRID_HD bool pairListHolds(float maxDisplacement2, float support, float skin) {
  const float half = 0.5f * skin * support * (1.0f - 1e-3f);
  return maxDisplacement2 < half * half;
}

struct PairListView {
  std::size_t first = 0;             // the list's first cell
  const std::uint64_t* start = nullptr;  // per group
  const std::uint32_t* count = nullptr;  // per cell
  const std::uint32_t* cells = nullptr;  // the candidates
};

NGRID_HD std::uint64_t listSlot(const PairListView& l, std::size_t c, std::uint32_t k) {
  const std::size_t i = c - l.first;
  return l.start[i / kListGroup] + std::uint64_t(kListGroup) * k + std::uint64_t(i % kListGroup);
}

// The candidates of cell c (the neighbours functor of the shared cell updates, kernels/wcsph_cell.hpp).
struct ListNeighbours {
  PairListView l;
  std::size_t c;
  template <class Visit>
  NGRID_HD void operator()(const Vec4&, Visit&& visit) const {
    const std::uint32_t n = l.count[c - l.first];
    const std::uint64_t s = listSlot(l, c, 0);
    for (std::uint32_t k = 0; k < n; ++k) visit(std::size_t(l.cells[s + std::uint64_t(kListGroup) * k] & kListCell));
  }
};

// Writes one cell's candidates into its slots in the list's order (those within the support at the
// build first, then the skin's, each in the order put): a close one forward from slot 0, a skin one
// backward from the last slot it may use (cap - 1), and at the end the skin's reversed into search
// order and moved down behind the close ones. cap: the cell's count where it is known (a counted
// fill), else its room (the CUDA one-pass fill); past cap nothing is written (the one-pass fill then
// moves the group and fills it again with its count known).
struct ListWriter {
  std::uint32_t* slots = nullptr;  // the cell's slot 0; slot k at slots[kListGroup * k]
  std::uint32_t cap = 0, close = 0, skin = 0;
  NGRID_HD void put(std::uint32_t entry, bool withinSupport) {
    if (withinSupport) {
      if (close + skin < cap) slots[std::size_t(kListGroup) * close] = entry;
      ++close;
    } else {
      if (close + skin < cap) slots[std::size_t(kListGroup) * (cap - 1 - skin)] = entry;
      ++skin;
    }
  }
  NGRID_HD std::uint32_t count() const { return close + skin; }
  NGRID_HD void finish() {
    if (close + skin > cap || skin == 0) return;
    std::uint32_t* s = slots;
    const std::size_t g = kListGroup;
    for (std::uint32_t a = cap - skin, b = cap - 1; a < b; ++a, --b) {  // into search order
      const std::uint32_t t = s[g * a];
      s[g * a] = s[g * b];
      s[g * b] = t;
    }
    for (std::uint32_t k = 0; close + skin < cap && k < skin; ++k) s[g * (close + k)] = s[g * (cap - skin + k)];
  }
};

// The candidates of the particle in cell c for the list, in the search's order: every cell the exact
// search visits (fluid cells only for a boundary particle) closer than the list's reach, itself
// excepted. listSpec: the search's bins, queried with the list's reach (src/search_choice.cpp).
// Only particles count (a fluid particle's neighbours of any kind, a boundary particle's fluid ones):
// the others add no pair term. Calls put(entry, within the support) for each (listEntry; the pair
// terms' own test, r^2 < h2; every one counts as within where !listSpec.closeFirst, so the list keeps
// the search's order); returns how many.
template <class Put>
NGRID_HD std::uint32_t forEachListCandidate(ConstStateView s, std::size_t c, const ExactSearchSpec& listSpec,
                                            const SearchEntry* entries, const std::uint32_t* binStart,
                                            const SphParams& p, Put&& put) {
  const std::uint32_t id = s.id[c];
  if (isFiller(id, p)) return 0;
  const Vec4 pa = s.posp[c];
  std::uint32_t n = 0;
  const bool aBoundary = isBoundary(id, p);
  forEachExactNeighbour(listSpec, entries, binStart, pa, aBoundary, [&](std::size_t j) {
    if (j == c) return;
    const std::uint32_t idj = s.id[j];
    if (aBoundary ? !isFluid(idj, p) : isFiller(idj, p)) return;
    const Vec4 pb = s.posp[j];
    const float dx = pa.x - pb.x, dy = pa.y - pb.y, dz = pa.z - pb.z;
    const float r2 = dx * dx + dy * dy + dz * dz;
    if (r2 < listSpec.reach2) {
      put(listEntry(j, isBoundary(idj, p)), r2 < p.h2 || !listSpec.closeFirst);
      ++n;
    }
  });
  return n;
}

// The inner list's test of a listed candidate at b for the particle at a: closer than its reach (reach2
// squared), for pruneCandidates and the pruning walk alike, so that both keep the same candidates.
NGRID_HD bool withinInnerReach(const Vec4& pa, const Vec4& pb, float reach2) {
  const float dx = pa.x - pb.x, dy = pa.y - pb.y, dz = pa.z - pb.z;
  return dx * dx + dy * dy + dz * dz < reach2;
}

// The interaction of the particle in cell c with its listed neighbours (the walk of both backends; the
// same pair terms in the same order as interactionCell over ListNeighbours, so the same bits): one
// loop for fluid and boundary particles, so that a warp holding both runs it once; each neighbour's
// kind from its entry, no id read.
// !SkipFar (gpu.list_walk = "prefetch", the CUDA default): every listed neighbour through the pair
// terms, the next one's state loaded before this one's terms, so that the loads overlap the terms.
// SkipFar (gpu.list_walk = "fused"; the CPU's walk): each lane first passes over its listed neighbours
// beyond the support (the pair terms' own test, kernels/wcsph_math.hpp: they would add nothing). On the
// card each skip is two dependent loads and a warp waits for its longest run of skips: an H200
// measured the interaction 1.7x slower with it (0.785 against 0.461 ms a step at 326k, 2.47 against
// 1.44 at 1.19M; bench/race/results/2026-12-24h_h200). On the CPU there is no warp to wait for: the
// skip measured 1.6% faster there (2 threads, the default dam break, 400 steps: the interaction 4.70
// against 4.78 ms a step, three runs each, 2026-12-24).
// Prune (the prefetch walk only): the walk of the list also prunes the inner list (pruneCandidates'
// test on the same positions, so the same inner list), its candidates written into out.slots at the
// list's slots of cell c; returns how many (else 0). A prune costs the walk over the list instead of
// the inner list, and the stores: a pass of its own, latency-bound on each candidate's two dependent
// loads, measured 2.6 times the walk's time a candidate (H100, 2026-12-24, ninth session).
// The prefetch walk's loop unrolled by two (the next neighbour's registers swapping roles instead of
// copied) measured 3% slower on an H100 (the interaction 1.104 against 1.065 ms at 1.19M): not unrolled.
struct PruneOut {
  std::uint32_t* slots = nullptr;  // the inner list's candidates
  float reach2 = 0;                // innerReach2
};
template <bool SkipFar = true, bool Prune = false>
NGRID_HD std::uint32_t listedInteractionCell(ConstStateView src, Vec4* res, const PairListView& l, std::size_t c,
                                             const SphParams& p, StepMaxima& m, PruneOut out = {}) {
  static_assert(!(SkipFar && Prune), "the prune runs in the prefetch walk");
  const Vec4 pa = src.posp[c], va = src.veld[c];
  const std::uint32_t id = src.id[c];
  const bool aFluid = isFluid(id, p);
  WcsphAccumulator acc;
  if (aFluid) acc.prime(pa, va, p);  // the cubic's tensile term of a: the same value, no test a pair
  const std::uint32_t n = l.count[c - l.first];
  const std::uint32_t* slot = n ? l.cells + listSlot(l, c, 0) : nullptr;
  std::uint32_t kept = 0;
  if (SkipFar) {
    std::uint32_t k = 0, e = 0;
    Vec4 pb{}, vb{};
    // The next listed neighbour within the support, its entry in e and its state in pb, vb.
    auto next = [&]() {
      while (k < n) {
        e = slot[std::size_t(kListGroup) * k];
        ++k;
        pb = src.posp[e & kListCell];
        const float dx = pa.x - pb.x, dy = pa.y - pb.y, dz = pa.z - pb.z;
        const float r2 = dx * dx + dy * dy + dz * dz;
        if (withinPairTerms(r2, p)) {
          vb = src.veld[e & kListCell];
          return true;
        }
      }
      return false;
    };
    while (next()) {
      if (aFluid) acc.addFluidPair(pa, va, pb, vb, (e & kListBoundary) != 0, p);
      else acc.addBoundaryPair(pa, va, pb, vb, p);
    }
  } else {
    std::uint32_t e = 0;
    Vec4 pb{}, vb{};
    if (n) {
      e = *slot;
      pb = src.posp[e & kListCell];
      vb = src.veld[e & kListCell];
    }
    std::uint32_t* to = Prune && n ? out.slots + listSlot(l, c, 0) : nullptr;
    for (std::uint32_t k = 0; k < n; ++k) {
      const std::uint32_t ek = e;
      const Vec4 pk = pb, vk = vb;
      if (k + 1 < n) {
        slot += kListGroup;
        e = *slot;
        pb = src.posp[e & kListCell];
        vb = src.veld[e & kListCell];
      }
      if (Prune && withinInnerReach(pa, pk, out.reach2)) {
        *to = ek;
        to += kListGroup;
        ++kept;
      }
      if (aFluid) acc.addFluidPair(pa, va, pk, vk, (ek & kListBoundary) != 0, p);
      else acc.addBoundaryPair(pa, va, pk, vk, p);
    }
  }
  res[c] = finishInteraction(acc, va, id, p, m);
  return kept;
}

// The inner list (grid.list_inner_skin, GROMACS' dynamic pruning: Pall et al. 2020, J. Chem. Phys.
// 153, 134110, rlist outer and inner): each cell's listed candidates closer than the support times
// (1 + inner skin) now, written in the list's order into the same slots of a second array (the
// outer's group starts, its own counts), walked instead of the outer list. The same argument as the
// outer's keeps it exact: while every particle has moved less than inner skin * support / 2 since the
// prune, and the outer list holds, the inner list holds every pair within the support. So a prune
// costs a pass over the outer list's positions, not a search, and the walk follows the pairs within
// about the support instead of the outer skin's candidates. Only the pairs within the support and
// their order decide the sums, and the inner list keeps both, so a walk of either list gives the
// same bits. Returns the inner count of cell c; reach2: (support (1 + inner skin))^2.
NGRID_HD std::uint32_t pruneCandidates(ConstStateView s, const PairListView& outer, std::uint32_t* innerSlots,
                                       std::size_t c, float reach2) {
  const std::uint32_t n = outer.count[c - outer.first];
  if (!n) return 0;
  const std::uint64_t s0 = listSlot(outer, c, 0);
  const std::uint32_t* from = outer.cells + s0;
  std::uint32_t* to = innerSlots + s0;
  const Vec4 pa = s.posp[c];
  std::uint32_t m = 0;
  for (std::uint32_t k = 0; k < n; ++k) {
    const std::uint32_t e = from[std::size_t(kListGroup) * k];
    if (withinInnerReach(pa, s.posp[e & kListCell], reach2)) to[std::size_t(kListGroup) * m++] = e;
  }
  return m;
}

// The inner list's reach squared, the same float on both backends.
inline float innerReach2(float support, float innerSkin) {
  const float r = support * (1.0f + innerSkin);
  return r * r;
}

// The displacements that decide the lists' fates (squared, m^2; inner 0 without an inner list).
struct ListDisplacement2 {
  float outer = 0, inner = 0;
};

// A cell's reference: its position at the build, and in its fourth slot whether it held a particle
// in the run then (1) or not (0: a filler, a void cell, an excluded particle): heldAtBuild.
NGRID_HD Vec4 listReference(ConstStateView s, std::size_t c, const SphParams& p) {
  const Vec4 q = s.posp[c];
  return {q.x, q.y, q.z, isFiller(s.id[c], p) ? 0.0f : 1.0f};
}

// What listDisplacement2 returns for a particle excluded since the build (kernels/excluded.hpp):
// more than any skin allows, so that the list is built anew without it (and a restart, which finds
// it excluded, does the same).
NGRID_HD bool heldAtBuild(const Vec4& ref) { return ref.w != 0.0f; }

constexpr float kExcludedSinceBuild = 1.0e30f;

// The squared displacement of the particle in cell c since the list's reference position of it;
// 0 for a cell without a real particle (fillers, void cells, excluded particles, which stay put),
// kExcludedSinceBuild for one excluded since the build.
NGRID_HD float listDisplacement2(ConstStateView s, std::size_t c, const Vec4& ref, const SphParams& p) {
  if (isFiller(s.id[c], p)) return heldAtBuild(ref) ? kExcludedSinceBuild : 0.0f;
  const Vec4 q = s.posp[c];
  const float dx = q.x - ref.x, dy = q.y - ref.y, dz = q.z - ref.z;
  return dx * dx + dy * dy + dz * dz;
}

}  // namespace ngrid
