// What the tests of an output's diagnostics share on either backend: a small dam break with a solid
// block in its path (0.4 x 0.1 x 0.3 m, the fluid a column at x = 0, the block at x 0.28 to 0.32),
// and the comparison of two sets of diagnostics.
#pragma once
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "src/diagnostics.hpp"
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

// a's diagnostics against b's: the sums (mass, energies, momentum, mean density and spread) equal
// bit for bit where relTol is 0, else within relTol of b's (at least of 1); the counts and the least
// and largest values always equal.
inline void expectSameDiagnostics(const Diagnostics& a, const Diagnostics& b, double relTol, const std::string& label) {
  auto sum = [&](double x, double y, const char* what) {
    if (relTol == 0.0) EXPECT_EQ(x, y) << label << ": " << what;
    else EXPECT_NEAR(x, y, relTol * std::max(1.0, std::fabs(y))) << label << ": " << what;
  };
  sum(a.mass, b.mass, "mass");
  sum(a.kinetic, b.kinetic, "kinetic energy");
  sum(a.potential, b.potential, "potential energy");
  sum(a.densityMean, b.densityMean, "mean density");
  sum(a.densityStd, b.densityStd, "density spread");
  for (int k = 0; k < 3; ++k) {
    sum(a.momentum[k], b.momentum[k], "momentum");
    EXPECT_EQ(a.maxPosition[k], b.maxPosition[k]) << label << ": largest position";
  }
  EXPECT_EQ(a.densityMin, b.densityMin) << label;
  EXPECT_EQ(a.densityMax, b.densityMax) << label;
  EXPECT_EQ(a.escaped, b.escaped) << label;
  EXPECT_EQ(a.excluded, b.excluded) << label;
}

}  // namespace ngrid::test
