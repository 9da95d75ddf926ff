#include "cpu_pair_list.hpp"

#include <omp.h>

#include <algorithm>
#include <stdexcept>
#include <string>

#include "wcsph_cell.hpp"

namespace ngrid::cpu {

void buildPairList(ConstStateView s, GridDims g, const ExactSearch& x, const ExactSearchSpec& listSpec, int k0,
                   int k1, const SphParams& p, PairList& l) {
  const std::size_t layer = std::size_t(g.nx) * std::size_t(g.ny);
  requireListFits(g, "pair list");
  l.first = layer * std::size_t(k0);
  l.cells = layer * std::size_t(k1 - k0);
  const std::size_t groups = (l.cells + kListGroup - 1) / kListGroup;
  l.count.assign(l.cells, 0);
  l.start.assign(groups + 1, 0);
  const SearchEntry* entries = x.entries.data();
  const std::uint32_t* bins = x.binStart.data();
  long long total = 0;
#pragma omp parallel for schedule(dynamic, 64) reduction(+ : total)
  for (long long gr = 0; gr < (long long)groups; ++gr) {
    std::uint32_t widest = 0;
    const std::size_t i1 = std::min(l.cells, std::size_t(gr + 1) * kListGroup);
    for (std::size_t i = std::size_t(gr) * kListGroup; i < i1; ++i) {
      const std::uint32_t n = forEachListCandidate(s, l.first + i, listSpec, entries, bins, p, [](std::uint32_t, bool) {});
      l.count[i] = n;
      widest = std::max(widest, n);
      total += n;
    }
    l.start[std::size_t(gr) + 1] = std::uint64_t(widest) * kListGroup;
  }
  for (std::size_t gr = 0; gr < groups; ++gr) l.start[gr + 1] += l.start[gr];
  l.candidates = total;
  l.slots.resize(l.start[groups]);
  l.ref.resize(l.cells);
  const PairListView v{l.first, l.start.data(), l.count.data(), nullptr};
  long long mismatch = -1;  // no throw inside the parallel loop
#pragma omp parallel for schedule(dynamic, 64) reduction(max : mismatch)
  for (long long i = 0; i < (long long)l.cells; ++i) {
    const std::size_t c = l.first + std::size_t(i);
    l.ref[std::size_t(i)] = listReference(s, c, p);
    const std::uint32_t counted = l.count[std::size_t(i)];
    ListWriter w{counted ? l.slots.data() + listSlot(v, c, 0) : nullptr, counted};
    const std::uint32_t n = forEachListCandidate(s, c, listSpec, entries, bins, p,
                                                 [&](std::uint32_t e, bool close) { w.put(e, close); });
    w.finish();
    if (n != l.count[std::size_t(i)]) mismatch = std::max(mismatch, (long long)c);
  }
  if (mismatch >= 0)
    throw std::logic_error("pair list: cell " + std::to_string(mismatch) + " found other candidates than it counted");
}

namespace {
void checkRange(const PairList& l, GridDims g, int k0, int k1) {
  const std::size_t layer = std::size_t(g.nx) * std::size_t(g.ny);
  if (layer * std::size_t(k0) < l.first || layer * std::size_t(k1) > l.first + l.cells)
    throw std::logic_error("pair list: layers [" + std::to_string(k0) + ", " + std::to_string(k1) +
                           ") lie outside the cells listed");
}
}  // namespace

StepMaxima listInteract(ConstStateView src, Vec4* res, GridDims g, const PairList& l, int k0, int k1,
                        const SphParams& p) {
  checkRange(l, g, k0, k1);
  const std::size_t layer = std::size_t(g.nx) * std::size_t(g.ny);
  const long long c0 = (long long)(layer * std::size_t(k0)), c1 = (long long)(layer * std::size_t(k1));
  const PairListView v = l.view();
  const int threads = omp_get_max_threads();
  std::vector<StepMaxima> perThread(static_cast<std::size_t>(threads), StepMaxima{});
#pragma omp parallel for schedule(dynamic, 256)
  for (long long c = c0; c < c1; ++c)
    listedInteractionCell(src, res, v, std::size_t(c), p, perThread[std::size_t(omp_get_thread_num())]);
  StepMaxima all;
  for (const StepMaxima& m : perThread) all.merge(m);
  return all;
}

float listMaxDisplacement2(ConstStateView s, const PairList& l, const SphParams& p) {
  return listMaxDisplacements2(s, l, p).outer;
}

void prunePairList(ConstStateView s, float support, const SphParams& p, PairList& l) {
  if (!l.inner()) throw std::logic_error("pair list: a prune without an inner skin");
  const float reach2 = innerReach2(support, l.innerSkin);
  l.innerCount.assign(l.cells, 0);
  l.innerSlots.resize(l.slots.size());
  l.innerRef.resize(l.cells);
  const PairListView outer = l.outerView();
  long long total = 0;
#pragma omp parallel for schedule(dynamic, 256) reduction(+ : total)
  for (long long i = 0; i < (long long)l.cells; ++i) {
    const std::size_t c = l.first + std::size_t(i);
    l.innerRef[std::size_t(i)] = listReference(s, c, p);
    const std::uint32_t m = pruneCandidates(s, outer, l.innerSlots.data(), c, reach2);
    l.innerCount[std::size_t(i)] = m;
    total += m;
  }
  l.innerCandidates = total;
}

ListDisplacement2 listMaxDisplacements2(ConstStateView s, const PairList& l, const SphParams& p) {
  float outer = 0.0f, inner = 0.0f;
  const bool in = l.inner();
#pragma omp parallel for schedule(static) reduction(max : outer, inner)
  for (long long i = 0; i < (long long)l.cells; ++i) {
    const std::size_t c = l.first + std::size_t(i);
    outer = std::max(outer, listDisplacement2(s, c, l.ref[std::size_t(i)], p));
    if (in) inner = std::max(inner, listDisplacement2(s, c, l.innerRef[std::size_t(i)], p));
  }
  return {outer, inner};
}

std::vector<std::pair<std::uint32_t, std::uint32_t>> listPairs(ConstStateView src, const PairList& l,
                                                               const SphParams& p) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> out;
  const PairListView v = l.view();
  for (std::size_t c = l.first; c < l.first + l.cells; ++c) {
    const std::uint32_t ida = src.id[c];
    if (isFiller(ida, p)) continue;
    const Vec4 pa = src.posp[c];
    ListNeighbours{v, c}(pa, [&](std::size_t n) {
      if (pairTermsCount(pa, ida, src.posp[n], src.id[n], p)) out.push_back({ida, src.id[n]});
    });
  }
  return out;
}

}  // namespace ngrid::cpu
