#include "search_choice.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <stdexcept>

namespace ngrid {

const ChoiceTable<NeighbourSearch>& choicesOf(NeighbourSearch) {
  static constexpr ChoiceTable<NeighbourSearch> table{kSearchRows};
  return table;
}

NeighbourSearch parseNeighbourSearch(const std::string& name, const std::string& key) {
  const ChoiceTable<NeighbourSearch>& t = choicesOf(NeighbourSearch{});
  if (const auto v = t.find(name)) return *v;
  const std::string hint =
      name == "ngrid" ? " (\"ngrid\" is now \"grid\", the exact grid, or \"stencil\", the paper's)" : "";
  throw std::runtime_error(t.unknown(key, name) + hint);
}

const char* searchName(NeighbourSearch s) { return choicesOf(s).name(s); }

ExactSearchSpec exactSearchFor(const Scene& s, const SphParams& p, double margin, double reachFactor) {
  ExactSearchSpec x;
  const double reach = double(p.h) * reachFactor, dp = s.spacing;
  const double bin = double(p.h) * s.binSize * (1.0 + 1e-5);
  x.invBin = float(1.0 / bin);
  double far = 0;
  for (int a = 0; a < 3; ++a) {
    x.lo[a] = float(s.boxMin[a] - margin);
    x.nb[a] = std::max(1, int(std::ceil((s.boxMax[a] - s.boxMin[a] + 2 * margin) / bin)));
    far = std::max({far, std::fabs(s.boxMin[a] - margin), std::fabs(s.boxMax[a] + margin)});
  }
  if (double(x.nb[0]) * x.nb[1] * x.nb[2] > 2.0e9)
    throw std::runtime_error("grid: the box holds more than 2e9 bins of grid.bin_size = " + std::to_string(s.binSize) +
                             " supports; raise grid.bin_size");
  x.bx = s.brickCells;
  // Rounding: a margin of 1e-4 of the reach and 16 float steps of the farthest coordinate, so that
  // no pair the physics counts (r^2 < h^2, in its own rounding) is culled.
  const double eps = 1e-4 * reach + 16.0 * far * double(FLT_EPSILON);
  x.reach2 = float((reach + eps) * (reach + eps));
  x.above = float(reach + eps);
  for (int a = 0; a < 3; ++a) {
    x.maxExtent[a] = float(s.brickExtent[a] * dp);
    x.below[a] = float(reach + double(x.maxExtent[a]) + 2 * eps);
  }
  return x;
}

}  // namespace ngrid
