// The harness of the stencil studies: the default scene with `--set key=value` overrides from the
// command line, stepped to its end, with the state handed to a callback at every output (and at
// the last step).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "src/simulation.hpp"

namespace ngrid::bench {

inline std::vector<std::string> setOverrides(int argc, char** argv) {
  std::vector<std::string> sets;
  for (int i = 1; i + 1 < argc; ++i)
    if (!std::strcmp(argv[i], "--set")) sets.push_back(argv[++i]);
  return sets;
}

// Calls atOutput(state) at every output of `sc`; returns the number of outputs.
template <class F>
int forEachOutput(Simulation& sim, const Scene& sc, F&& atOutput) {
  const long every = std::max(1L, long(std::llround(sc.outputInterval / sim.physics().dt)));
  const long total = long(std::ceil(sc.endTime / sim.physics().dt));
  int outputs = 0;
  for (;;) {
    if (sim.step() % every == 0 || sim.step() == total) {
      atOutput(sim.fetch());
      ++outputs;
    }
    if (sim.step() >= total) break;
    sim.advance();
  }
  return outputs;
}

}  // namespace ngrid::bench
