// The exact grid's pair list on the CPU (kernels/pair_list.hpp): its build from the step's search,
// the interaction over it, the displacement check. Results do not depend on the thread count.
#pragma once
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "cpu_exact.hpp"
#include "pair_list.hpp"

namespace ngrid::cpu {

struct PairList {
  std::size_t first = 0, cells = 0;  // the cells listed: [first, first + cells)
  std::vector<std::uint64_t> start;  // per group, and the total at [groups]
  std::vector<std::uint32_t> count;  // per cell
  std::vector<std::uint32_t> slots;  // the candidates (groups of 32 lists, interleaved)
  std::vector<Vec4> ref;             // per cell: its position at the build
  long long candidates = 0;          // listed candidates of the last build
  // The inner list (innerSkin > 0, pruneCandidates): per cell its count, its candidates in the outer
  // list's slots, its position at the prune.
  float innerSkin = 0;
  std::vector<std::uint32_t> innerCount, innerSlots;
  std::vector<Vec4> innerRef;
  long long innerCandidates = 0;  // of the last prune
  bool inner() const { return innerSkin > 0; }
  PairListView outerView() const { return {first, start.data(), count.data(), slots.data()}; }
  // What the interaction walks: the inner list where there is one, else the list.
  PairListView view() const {
    return inner() ? PairListView{first, start.data(), innerCount.data(), innerSlots.data()} : outerView();
  }
  std::size_t bytes() const {
    return start.capacity() * sizeof(std::uint64_t) +
           (count.capacity() + slots.capacity() + innerCount.capacity() + innerSlots.capacity()) *
               sizeof(std::uint32_t) +
           (ref.capacity() + innerRef.capacity()) * sizeof(Vec4);
  }
};

// The list of the cells of layers [k0, k1) from the search x (built on s), queried with listSpec.
void buildPairList(ConstStateView s, GridDims g, const ExactSearch& x, const ExactSearchSpec& listSpec, int k0,
                   int k1, const SphParams& p, PairList& l);
// WCSPH: the interaction of the cells of layers [k0, k1) (within the list's) over the list, into res.
StepMaxima listInteract(ConstStateView src, Vec4* res, GridDims g, const PairList& l, int k0, int k1,
                        const SphParams& p);
// The largest squared displacement of a real particle of the list's cells since its build.
float listMaxDisplacement2(ConstStateView s, const PairList& l, const SphParams& p);
// The inner list (l.innerSkin > 0) from the outer at the positions now, support: the pairs' cutoff.
void prunePairList(ConstStateView s, float support, const SphParams& p, PairList& l);
// The largest squared displacements since the build and since the prune (0 without an inner list).
ListDisplacement2 listMaxDisplacements2(ConstStateView s, const PairList& l, const SphParams& p);
// The pairs (id of a, id of b) the interaction over the list evaluates now: its candidates kept by
// the pair terms' own test. For the tests, which compare them with a brute-force search.
std::vector<std::pair<std::uint32_t, std::uint32_t>> listPairs(ConstStateView src, const PairList& l,
                                                               const SphParams& p);

}  // namespace ngrid::cpu
