// WCSPH's symplectic integrator (physics.integrator = "symplectic", kernels/symplectic_math.hpp) on the
// GPU against the CPU backend: the default dam break at dp = 0.025 m (DBC walls), from the placed start
// with the fluid jittered by up to 0.2 dp, with the exact grid (its pair list at the default skin, at a
// thin skin that rebuilds every few steps, and without a list) and with the comparator.
//
// Reproducible build: every step's dt (the smaller of the predictor's and the corrector's) and the
// simulated time, and the state with the step's memory (v^n, rho^n) bit for bit after the predictor
// and corrector of several steps. Fast build: 150 steps by statistics (no bad cell, the energy within
// 1% of the CPU's and never 1% above its start, the kinetic energy within 5%, the time within 1e-3).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "gpu_run_checks.hpp"

namespace ngrid::gputest {
namespace {

Simulation symplecticSim(const std::string& backend, const std::string& neighbors,
                         const std::vector<std::string>& sets = {}) {
  std::vector<std::string> all{"physics.integrator=symplectic"};
  all.insert(all.end(), sets.begin(), sets.end());
  return damBreak(backend, neighbors, all);
}

struct Case {
  std::string neighbors;
  std::vector<std::string> sets;
  std::string name;
};

std::vector<Case> cases() {
  return {{"grid", {}, "the exact grid, its pair list (the default skin)"},
          {"grid", {"grid.list_skin=0.003"}, "the exact grid, a thin skin (a build every few steps)"},
          {"grid", {"grid.list_skin=0"}, "the exact grid without a list"},
          {"uniform", {}, "the comparator"}};
}

TEST_F(GpuTest, ReproducibleSymplecticEqualsCpuForNSteps) {
  SKIP_UNLESS_REPRODUCIBLE("the bit-equal symplectic state after N steps");
  const int N = 30;
  const std::vector<int> checked = {1, 2, 15, N};
  for (const Case& k : cases()) {
    SCOPED_TRACE(k.name);
    Simulation cpu = symplecticSim("cpu", k.neighbors, k.sets), gpu = symplecticSim("cuda", k.neighbors, k.sets);
    ASSERT_EQ(gpu.integrator(), "symplectic");
    const HostState start = jitteredFluid(cpu.fetch(), cpu.scene().spacing, 7);
    stepSideBySide(cpu, gpu, start, N, checked, [](int, const HostState&) {});
    if (HasFatalFailure()) return;
    // The step varied (the test would not see a wrong dt otherwise), and the particles moved.
    EXPECT_LT(cpu.timeSteps().min, cpu.timeSteps().max);
    EXPECT_EQ(gpu.timeSteps().min, cpu.timeSteps().min);
    EXPECT_EQ(gpu.timeSteps().max, cpu.timeSteps().max);
    EXPECT_EQ(gpu.solver().firstBadCell(), -1);
    std::printf("[symplectic, %s] %d steps to t = %.9g s, bit for bit; %s\n", k.name.c_str(), N, gpu.time(),
                gpu.solver().device().c_str());
  }
}

TEST_F(GpuTest, FastBuildSymplecticLongRunStatistics) {
  const int steps = 150;
  for (const Case& k : cases()) {
    if (k.sets.size() && k.sets[0] == "grid.list_skin=0.003") continue;  // the repro test covers the builds
    SCOPED_TRACE(k.name);
    Simulation cpu = symplecticSim("cpu", k.neighbors, k.sets), gpu = symplecticSim("cuda", k.neighbors, k.sets);
    const double e0 = computeDiagnostics(cpu.fetch(), cpu.params()).total();
    for (int i = 0; i < steps; ++i) cpu.advance(), gpu.advance();
    expectStatisticallyClose(cpu, gpu, "symplectic long run, " + k.name + ", " + std::to_string(steps) + " steps");
    // The model loses energy: never 1% above the start.
    EXPECT_LE(computeDiagnostics(gpu.fetch(), gpu.params()).total(), e0 + 0.01 * std::fabs(e0));
  }
}

}  // namespace
}  // namespace ngrid::gputest
