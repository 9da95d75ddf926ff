// The exact neighbourhood grid on the CPU (kernels/exact_search.hpp): the per-step build of the
// entries and bins, and the gathers over them. Results do not depend on the thread count.
#pragma once
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "exact_search.hpp"
#include "particle_state.hpp"
#include "sph_params.hpp"
#include "wcsph_math.hpp"

namespace ngrid::cpu {

// The search structure of one step, over every layer the backend holds (halo layers included).
struct ExactSearch {
  ExactSearchSpec spec;
  std::vector<SearchEntry> entries;     // sorted by bin, then in generation order
  std::vector<std::uint32_t> binStart;  // bins() + 1
  std::size_t bricks = 0;               // bricks with a real particle
  std::size_t splitBricks = 0;          // of those, split into their cells (a box beyond maxExtent)
  // scratch
  std::vector<SearchEntry> unsorted;
  std::vector<std::uint32_t> offsets, keys;
};

void buildExactSearch(ConstStateView s, GridDims g, const SphParams& p, ExactSearch& x);

// WCSPH: the interaction of the cells of layers [k0, k1) over the exact search, into res.
StepMaxima exactInteract(ConstStateView src, Vec4* res, GridDims g, const ExactSearch& x, int k0, int k1,
                         const SphParams& p);
// Mueller: density and pressure src -> dst; forces and integration src -> dst (first bad cell or -1).
void exactDensity(ConstStateView src, StateView dst, GridDims g, const ExactSearch& x, int k0, int k1,
                  const SphParams& p);
long long exactForces(ConstStateView src, StateView dst, GridDims g, const ExactSearch& x, int k0, int k1,
                      const SphParams& p);

// What the search costs and finds over the cells of layers [k0, k1): the cells it visits, and of
// those the pairs within the support that interact (fluid with any real particle, boundary with fluid).
struct SearchCounts {
  long long candidates = 0, pairs = 0;
};
// The pairs (id of a, id of b) that the interaction of the cells of layers [k0, k1) evaluates: its
// own candidates (the functor of exactInteract) kept by the pair terms' own test (kernels/wcsph_math.hpp:
// a fluid particle with any real particle, a boundary particle with fluid, closer than the support and
// not coincident). For the tests, which compare them with every pair of a brute-force search.
std::vector<std::pair<std::uint32_t, std::uint32_t>> exactPairs(ConstStateView src, GridDims g, const ExactSearch& x,
                                                                int k0, int k1, const SphParams& p);
// What the default CUDA kernel's warps of 8 x 4 cells (ExactWarpShape<4>, interactQueued) do
// over the cells of layers [k0, k1), counted on the host: per warp with a real particle, the entries
// its bins hold (scanned), those within reach of its box (each box-tested by every lane), and per
// lane the entries within reach of its particle, the cells it tests and the pairs it keeps; for the
// lanes' work the mean over real lanes and the mean over warps of the warp's largest (the SIMT cost).
struct WarpCounts {
  long long warps = 0, lanes = 0;               // warps with a real particle; their real lanes
  long long scanned = 0, nearWarp = 0;          // summed over warps
  long long laneEntries = 0, laneCells = 0, lanePairs = 0;        // summed over real lanes
  long long maxEntries = 0, maxCells = 0, maxPairs = 0;           // summed over warps: the warp's largest lane
  // The entries near the warp that some lane can use: within reach of the box of its fluid lanes, or
  // holding fluid and within reach of the box of all its lanes (a boundary lane takes fluid only).
  long long nearUsable = 0;                                       // summed over warps
  long long usablePairs = 0;  // the lanes' pairs in those entries: all of lanePairs, or the kernel would lose some
  long long boundaryWarps = 0, boundaryScanned = 0, boundaryNear = 0;  // warps without a fluid lane
};
WarpCounts exactWarpCounts(ConstStateView src, GridDims g, const ExactSearch& x, int k0, int k1, const SphParams& p);
SearchCounts exactSearchCounts(ConstStateView src, GridDims g, const ExactSearch& x, int k0, int k1,
                               const SphParams& p);

}  // namespace ngrid::cpu
