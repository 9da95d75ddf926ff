// mDBC walls (boundary.model = "mdbc", kernels/mdbc_math.hpp) on the GPU against the CPU backend: the
// default dam break at dp = 0.025 m, from the placed start with the fluid jittered by up to 0.2 dp, with
// the exact grid (its pair list, and without a list) and with the comparator; each extrapolation, with
// Verlet and with the symplectic integrator, and DualSPHysics 5.4's penetration control (symplectic).
//
// Reproducible build: every step's dt and the simulated time, and the state (boundary densities and
// pressures from the ghost nodes, the Verlet or symplectic memory) bit for bit after several steps; and
// the walls are mDBC's, not DBC's (the state parts from a DBC run's at the first step). Fast build: 100
// steps by statistics (no bad cell, the energy within 1% of the CPU's, the kinetic energy within 5%).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "gpu_run_checks.hpp"

namespace ngrid::gputest {
namespace {

struct Case {
  std::string neighbors;
  std::vector<std::string> sets;
  bool fastToo = false;  // also in the fast build's long run
};

std::string describe(const Case& k) {
  std::string s = k.neighbors;
  for (const std::string& x : k.sets) s += ", " + x;
  return s;
}

std::vector<Case> cases() {
  const std::vector<std::string> grad = {"boundary.model=mdbc", "boundary.mdbc_extrapolation=gradient",
                                         "physics.integrator=symplectic"};
  const std::vector<std::string> clone = {"boundary.model=mdbc", "boundary.mdbc_extrapolation=pressure_clone"};
  const std::vector<std::string> shep = {"boundary.model=mdbc", "boundary.mdbc_extrapolation=shepard"};
  std::vector<std::string> noPen = grad;
  noPen.push_back("boundary.mdbc_no_penetration=true");
  std::vector<std::string> gradNoList = grad;
  gradNoList.push_back("grid.list_skin=0");
  return {{"grid", grad, true},       {"grid", clone, true},     {"grid", shep},
          {"grid", noPen, true},      {"grid", gradNoList},      {"uniform", grad, true},
          {"uniform", clone},         {"uniform", noPen}};
}

TEST_F(GpuTest, ReproducibleMdbcEqualsCpuForNSteps) {
  SKIP_UNLESS_REPRODUCIBLE("the bit-equal mDBC state after N steps");
  const int N = 20;
  const std::vector<int> checked = {1, 2, 10, N};
  for (const Case& k : cases()) {
    SCOPED_TRACE(describe(k));
    Simulation cpu = damBreak("cpu", k.neighbors, k.sets), gpu = damBreak("cuda", k.neighbors, k.sets);
    const HostState start = jitteredFluid(cpu.fetch(), cpu.scene().spacing, 13);
    // The same start with DBC walls: mDBC must change the first step (else the test could not fail).
    std::vector<std::string> dbcSets;
    for (const std::string& x : k.sets)
      if (x.rfind("boundary.", 0) != 0) dbcSets.push_back(x);
    Simulation dbc = damBreak("cuda", k.neighbors, dbcSets);
    dbc.restore(RunPoint{}, start);
    dbc.advance();
    const HostState dbcStep = dbc.fetch();
    stepSideBySide(cpu, gpu, start, N, checked, [&](int step, const HostState& b) {
      if (step == 1) EXPECT_NE(firstDifference(dbcStep, b), -1) << "mDBC's step equals DBC's";
    });
    if (HasFatalFailure()) return;
    EXPECT_EQ(gpu.solver().firstBadCell(), -1);
    std::printf("[mdbc, %s] %d steps to t = %.9g s, bit for bit; %s\n", describe(k).c_str(), N, gpu.time(),
                gpu.solver().device().c_str());
  }
}

TEST_F(GpuTest, FastBuildMdbcLongRunStatistics) {
  const int steps = 100;
  for (const Case& k : cases()) {
    if (!k.fastToo) continue;
    SCOPED_TRACE(describe(k));
    Simulation cpu = damBreak("cpu", k.neighbors, k.sets), gpu = damBreak("cuda", k.neighbors, k.sets);
    for (int i = 0; i < steps; ++i) cpu.advance(), gpu.advance();
    expectStatisticallyClose(cpu, gpu, "mdbc long run, " + describe(k) + ", " + std::to_string(steps) + " steps");
  }
}

}  // namespace
}  // namespace ngrid::gputest
