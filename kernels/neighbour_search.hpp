// The neighbour-search seam: how a solver finds the neighbours of a particle. Three searches
// implement it, on both backends (the registry of their names is src/choices.hpp):
//   Grid     the exact neighbourhood grid (kernels/exact_search.hpp): the grid's bricks as
//            bounding-boxed clusters, binned each step; every pair within the support is visited
//   Stencil  the paper's fixed stencil over the grid (kernels/ngrid_gather.hpp): approximate, its
//            recall measured; kept for the paper's tables
//   Uniform  the comparator: a cell list of cells of h (kernels/uniform_gather.hpp)
// Grid and Stencil run on the neighbourhood grid's state (NgridBackend, src/ngrid_solver.hpp), the
// comparator on a state sorted by cell (UniformBackend, src/uniform_solver.cpp).
#pragma once
#include <vector>

#include "exact_search.hpp"
#include "stencil.hpp"

namespace ngrid {

enum class NeighbourSearch : int { Grid = 0, Stencil = 1, Uniform = 2 };

// What a search needs of the grid and of the run; each search answers for itself here, so that the
// solver and the simulation ask the search instead of testing its name.
struct SearchTraits {
  bool onGrid;           // runs on the neighbourhood grid's state (else the comparator's)
  bool exact;            // every pair within the support is visited
  bool measuresRecall;   // an approximation whose recall is sampled at outputs and drives re-layouts
  bool voidCells;        // lays a tank's empty sites as void cells (src/void_cells.hpp) by default
  bool overlapsHalo;     // computes interior layers while the halo messages fly
  bool severalRanks;     // runs on Z slabs over several ranks
};

constexpr SearchTraits traitsOf(NeighbourSearch s) {
  switch (s) {
    case NeighbourSearch::Grid: return {true, true, false, false, false, true};
    case NeighbourSearch::Stencil: return {true, false, true, true, true, true};
    case NeighbourSearch::Uniform: return {false, true, false, false, false, false};
  }
  return {false, false, false, false, false, false};
}

// How a grid backend finds the neighbours of its cells.
struct GridSearch {
  NeighbourSearch kind = NeighbourSearch::Stencil;
  std::vector<CellOffset> stencil;  // Stencil: the offsets, in order
  ExactSearchSpec exact;            // Grid: the bricks and bins
  // Grid, WCSPH: the pair list's skin, a fraction of the support (0: no list, the search every
  // step; kernels/pair_list.hpp), and the search's bins queried with the list's reach.
  float listSkin = 0;
  ExactSearchSpec list;
  // The inner list's skin (grid.list_inner_skin; 0: none, the outer list walked): pruned from the
  // list whenever a particle has moved half of it (kernels/pair_list.hpp pruneCandidates).
  float listInnerSkin = 0;
};

inline GridSearch stencilSearch(const std::vector<CellOffset>& st) {
  GridSearch g;
  g.kind = NeighbourSearch::Stencil;
  g.stencil = st;
  return g;
}

}  // namespace ngrid
