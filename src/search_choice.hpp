// The neighbour searches by name (run.neighbors, --neighbors), and the exact grid's parameters
// derived from a scene. The searches themselves: kernels/neighbour_search.hpp.
#pragma once
#include <string>

#include "kernels/choice_table.hpp"
#include "kernels/neighbour_search.hpp"
#include "kernels/sph_params.hpp"
#include "scene.hpp"

namespace ngrid {

// The searches' table (kernels/choice_table.hpp), the default first.
inline constexpr Choice<NeighbourSearch> kSearchRows[] = {
    {NeighbourSearch::Grid, "grid",
     "the exact neighbourhood grid (default): the grid's bricks as boxed clusters, every pair within the support"},
    {NeighbourSearch::Stencil, "stencil",
     "the paper's fixed stencil over the grid: approximate, its recall sampled (the paper's tables)"},
    {NeighbourSearch::Uniform, "uniform", "the comparator: a cell list of cells of h, one rank only"},
};
const ChoiceTable<NeighbourSearch>& choicesOf(NeighbourSearch);  // run.neighbors, --neighbors

// The search named `name`, or an error naming `key` and listing the known names (and what became
// of the old name "ngrid").
NeighbourSearch parseNeighbourSearch(const std::string& name, const std::string& key);
const char* searchName(NeighbourSearch s);

// The exact grid's bricks and bins for a scene (the same on every rank and backend): bins of
// grid.bin_size supports over the box widened by `margin` (m) on every side, bricks of
// grid.brick_cells cells, boxes of at most grid.brick_extent spacings per axis. reachFactor: the
// queries' reach in supports (the pair list's 1 + grid.list_skin); the bins stay those of the support.
ExactSearchSpec exactSearchFor(const Scene& s, const SphParams& p, double margin, double reachFactor = 1.0);

}  // namespace ngrid
