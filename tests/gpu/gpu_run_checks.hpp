// Helpers of the GPU tests that run whole simulations: the default dam break at dp = 0.025 m on a
// backend, and the fast build's long-run check by statistics.
#pragma once
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "gpu_test_util.hpp"
#include "src/diagnostics.hpp"
#include "src/scene.hpp"
#include "src/simulation.hpp"

namespace ngrid::gputest {

// The default dam break under WCSPH at dp = 0.025 m with `sets` added, on backend with neighbors.
inline Simulation damBreak(const std::string& backend, const std::string& neighbors,
                           const std::vector<std::string>& sets) {
  std::vector<std::string> all{"physics.model=wcsph", "physics.spacing=0.025"};
  all.insert(all.end(), sets.begin(), sets.end());
  SimulationOptions o;
  o.backend = backend;
  o.neighbors = neighbors;
  return Simulation(defaultScene(all), o);
}

// The reproducible build's side-by-side run: both from `start` (as from a checkpoint at step 0), n
// steps, every step's dt and simulated time equal, and at the steps in `checked` the state with its
// memory bit for bit, then onChecked(step, the GPU's state) for a test's own checks. A fatal failure
// ends the run (the caller returns on HasFatalFailure()).
template <class OnChecked>
void stepSideBySide(Simulation& cpu, Simulation& gpu, const HostState& start, int n, const std::vector<int>& checked,
                    OnChecked&& onChecked) {
  cpu.restore(RunPoint{}, start);
  gpu.restore(RunPoint{}, start);
  for (int step = 1; step <= n; ++step) {
    cpu.advance();
    gpu.advance();
    SCOPED_TRACE("step " + std::to_string(step));
    ASSERT_EQ(gpu.timeSteps().last, cpu.timeSteps().last) << "the step (from the interactions' maxima) differs";
    ASSERT_EQ(gpu.time(), cpu.time());
    if (std::find(checked.begin(), checked.end(), step) == checked.end()) continue;
    const HostState a = cpu.fetch(), b = gpu.fetch();
    ASSERT_TRUE(a.withPrev && b.withPrev);
    ASSERT_EQ(a.dims, b.dims);
    EXPECT_SAME_STATE(a, b);
    onChecked(step, b);
  }
}

// After the same steps from the same start, the builds diverge by ulps the flow amplifies: no bad
// cell and nothing non-finite on the GPU, the mechanical energy within 1% of the CPU's, the kinetic
// energy within 5%, the simulated time within 1e-3. what names the run in the log line.
inline void expectStatisticallyClose(Simulation& cpu, Simulation& gpu, const std::string& what) {
  const HostState a = cpu.fetch(), b = gpu.fetch();
  EXPECT_EQ(gpu.solver().firstBadCell(), -1);
  EXPECT_TRUE(allFinite(b));
  const Diagnostics da = computeDiagnostics(a, cpu.params()), db = computeDiagnostics(b, gpu.params());
  std::printf("[%s] time cpu %.6g s gpu %.6g s; energy cpu %.6g J gpu %.6g J; kinetic cpu %.4g J gpu %.4g J\n",
              what.c_str(), cpu.time(), gpu.time(), da.total(), db.total(), da.kinetic, db.kinetic);
  EXPECT_NEAR(db.total(), da.total(), 0.01 * std::fabs(da.total()));
  ASSERT_GT(da.kinetic, 0.0);
  EXPECT_NEAR(db.kinetic, da.kinetic, 0.05 * da.kinetic);
  EXPECT_NEAR(gpu.time(), cpu.time(), 1e-3 * cpu.time());
}

}  // namespace ngrid::gputest
