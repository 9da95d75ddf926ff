// What the neighbour-search tests share: the pairs a brute force over all particles finds, and the
// small tank their adversarial scenes are built in.
#pragma once
#include <algorithm>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "kernels/host_state.hpp"
#include "kernels/wcsph_math.hpp"

namespace ngrid::test {

using Pairs = std::vector<std::pair<std::uint32_t, std::uint32_t>>;

// Every pair (ids) of real particles that the interaction must evaluate (the pair terms' own test,
// pairTermsCount), by looking at all of them; sorted.
inline Pairs brutePairs(const HostState& s, const SphParams& p) {
  std::vector<std::size_t> real;
  for (std::size_t c = 0; c < s.size(); ++c)
    if (isActive(s.id[c], p.nReal)) real.push_back(c);
  Pairs out;
  for (std::size_t a : real)
    for (std::size_t b : real)
      if (pairTermsCount(s.posp[a], s.id[a], s.posp[b], s.id[b], p)) out.push_back({s.id[a], s.id[b]});
  std::sort(out.begin(), out.end());
  return out;
}

// A 0.3 x 0.12 x 0.25 m tank at dp 0.015, no outputs, with `extra` (fluid, solids, keys) appended.
inline std::string searchTestTank(const std::string& name, const std::string& extra) {
  std::ostringstream t;
  t << "name = \"" << name << "\"\n[box]\nmin = [0.0, 0.0, 0.0]\nmax = [0.3, 0.12, 0.25]\n"
    << "[physics]\nspacing = 0.015\n[run]\nend_time = 1.0\noutput_interval = 0.0\ncheckpoint_interval = 0.0\n"
    << "final_checkpoint = false\n[output]\nformat = \"none\"\n"
    << extra;
  return t.str();
}

}  // namespace ngrid::test
