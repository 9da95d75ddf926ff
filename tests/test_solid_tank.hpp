// A small dam break with a solid block in its path (0.4 x 0.1 x 0.3 m, the fluid a column at x = 0,
// the block at x 0.28 to 0.32), for the tests of an output's diagnostics on either backend.
#pragma once
#include <sstream>
#include <string>

#include "src/scene.hpp"

namespace ngrid::test {

inline Scene solidTank(const std::string& neighbors, double spacing) {
  std::ostringstream t;
  t << "name = \"sums\"\n[box]\nmin = [0.0, 0.0, 0.0]\nmax = [0.4, 0.1, 0.3]\n"
    << "[[fluid]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.15, 0.1, 0.2]\n"
    << "[[solid]]\nmin = [0.28, 0.0, 0.0]\nmax = [0.32, 0.1, 0.06]\n"
    << "[physics]\nspacing = " << spacing << "\n[output]\nformat = \"none\"\n[run]\nneighbors = \"" << neighbors
    << "\"\n";
  return parseScene(t.str(), "<solid tank>", {});
}

}  // namespace ngrid::test
