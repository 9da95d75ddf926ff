// The weakly compressible SPH model in whole flows, on the CPU: a tank of still water stays still
// and hydrostatic (and its probes read the depth and rho0 g depth), and a dam break loses energy
// instead of gaining it, with no fluid particle through a wall and the neighbour recall at 0.99.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "src/commands.hpp"
#include "src/diagnostics.hpp"
#include "kernels/probe_math.hpp"
#include "src/simulation.hpp"
#include "test_util.hpp"

namespace ngrid {
namespace {

constexpr double kG = 9.81;

// 0.3 m of water in a 0.2 x 0.1 m tank, at dp = 0.02 m (750 fluid particles), with a height gauge and
// pressure probes down the middle.
Scene stillTank(const std::vector<std::string>& sets = {}) {
  // (sets go in after the file's own keys)
  std::ostringstream t;
  t << "name = \"still_tank\"\n"
    << "[box]\nmin = [0.0, 0.0, 0.0]\nmax = [0.2, 0.1, 0.4]\n"
    << "[[fluid]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.2, 0.1, 0.3]\n"
    << "[physics]\nspacing = 0.02\n"
    << "[run]\nend_time = 1.0\noutput_interval = 0.05\n[output]\nformat = \"none\"\n"
    << "[[probe]]\nname = \"H\"\nkind = \"height\"\nposition = [0.1, 0.05, 0.0]\n";
  for (int d : {5, 10, 15, 20, 25})
    t << "[[probe]]\nname = \"P" << d << "\"\nkind = \"pressure\"\nposition = [0.1, 0.05, " << 0.3 - 0.01 * d << "]\n";
  return parseScene(t.str(), "<still tank>", sets);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

struct Speeds {
  double median = 0, max = 0;
};

Speeds fluidSpeeds(const HostState& s) {
  std::vector<double> v;
  for (std::size_t c = 0; c < s.size(); ++c)
    if (s.id[c] < s.nFluid()) {
      const Vec4 u = s.veld[c];
      v.push_back(std::sqrt(double(u.x) * u.x + double(u.y) * u.y + double(u.z) * u.z));
    }
  Speeds out;
  out.median = median(v);
  out.max = v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
  return out;
}

// The top of the fluid: the mean height of the particles of the highest lattice layer's worth (the
// fluid's column count), plus half a spacing.
double surfaceHeight(const HostState& s, std::size_t perLayer, double dp) {
  std::vector<double> z;
  for (std::size_t c = 0; c < s.size(); ++c)
    if (s.id[c] < s.nFluid()) z.push_back(s.posp[c].z);
  std::sort(z.begin(), z.end(), std::greater<double>());
  double sum = 0;
  for (std::size_t i = 0; i < perLayer; ++i) sum += z[i];
  return sum / double(perLayer) + 0.5 * dp;
}

// A second of still water: the worst fluid speeds, surface height and energy rise, and pressure
// against depth averaged over the second half second, both per particle (mean of p - rho0 g depth
// over each lattice layer) and interpolated at the tank's centre line (Shepard, as a probe reads
// it), at the interior depths (a support, 0.07 m, or more from the surface and the floor).
struct StillRun {
  double worstMedian = 0, worstMax = 0, worstSurface = 0, worstEnergy = -1e300, c = 0, e0 = 0;
  double lowest = 1e300;  // the lowest fluid particle's height over the run
  std::vector<std::pair<double, double>> particleError, fieldError;  // (depth, relative error of the mean)
};

StillRun runStill(const std::vector<std::string>& sets) {
  const Scene sc = stillTank(sets);
  SimulationOptions o;
  o.backend = "cpu";
  Simulation sim(sc, o);
  const double H = 0.3, dp = sc.spacing, rho0g = sc.restDensity * kG;
  StillRun r;
  r.c = std::sqrt(kG * H);
  const double e0 = r.e0 = computeDiagnostics(sim.fetch(), sim.params()).total();
  const std::size_t perLayer = 10 * 5;
  std::map<long, std::pair<double, double>> layers;  // layer index -> (sum of p - rho0 g depth, count)
  std::map<long, double> depthOf;
  std::vector<ProbePoint> column;
  for (double z = 0.08; z < 0.225; z += dp) column.push_back({0.1f, 0.05f, float(z), kProbePressure});
  std::vector<double> fieldSum(column.size(), 0.0);
  int fieldSamples = 0;
  while (sim.time() < 1.0) {
    for (int i = 0; i < 100; ++i) sim.advance();
    const HostState s = sim.fetch();
    const Speeds v = fluidSpeeds(s);
    r.worstMedian = std::max(r.worstMedian, v.median);
    r.worstMax = std::max(r.worstMax, v.max);
    const double top = surfaceHeight(s, perLayer, dp);
    r.worstSurface = std::max(r.worstSurface, std::fabs(top - H));
    r.worstEnergy = std::max(r.worstEnergy, computeDiagnostics(s, sim.params()).total() - e0);
    std::vector<double> z;
    for (std::size_t k = 0; k < s.size(); ++k)
      if (s.id[k] < s.nFluid()) z.push_back(s.posp[k].z);
    std::sort(z.begin(), z.end());
    r.lowest = std::min(r.lowest, z.front());
    if (sim.time() < 0.5) continue;
    for (std::size_t k = 0; k < s.size(); ++k)
      if (s.id[k] < s.nFluid()) {
        const long layer = std::lround(s.posp[k].z / dp - 0.5);
        auto& l = layers[layer];
        l.first += s.posp[k].w - rho0g * (top - s.posp[k].z);
        l.second += 1;
        depthOf[layer] = top - (layer + 0.5) * dp;
      }
    const std::vector<double> sums = sim.solver().probeSums(column);
    for (std::size_t q = 0; q < column.size(); ++q)
      fieldSum[q] += probeReading(column[q], sums[2 * q], sums[2 * q + 1]) - rho0g * (H - column[q].z);
    ++fieldSamples;
  }
  for (const auto& [k, l] : layers) {
    const double depth = depthOf[k];
    if (depth >= 0.07 && H - depth >= 0.07) r.particleError.push_back({depth, l.first / l.second / (rho0g * depth)});
  }
  for (std::size_t q = 0; q < column.size(); ++q) {
    const double depth = H - column[q].z;
    r.fieldError.push_back({depth, fieldSum[q] / fieldSamples / (rho0g * depth)});
  }
  return r;
}

void expectStill(const StillRun& r) {
  EXPECT_LT(r.worstMedian, 0.01 * r.c) << "median speed";
  EXPECT_LT(r.worstMax, 0.05 * r.c) << "max speed";
  EXPECT_LT(r.worstSurface, 0.01 * 0.3) << "free surface";
  EXPECT_LE(r.worstEnergy, 1e-7 * std::fabs(r.e0)) << "mechanical energy rose above its initial value";
}

TEST(StillWater, StaysStillAndHydrostaticForOneSecond) {
  const StillRun r = runStill({});
  expectStill(r);
  ASSERT_GE(r.fieldError.size(), 6u);
  for (const auto& [depth, e] : r.fieldError) EXPECT_LT(std::fabs(e), 0.03) << "pressure field at depth " << depth;
  // Per particle the pressure carries a layer-by-layer pattern in this narrow tank: every fluid
  // particle is within a support of a wall, where the Fourtakas term (DualSPHysics' DensityDT=2) is
  // off, so nothing damps it (measured: up to 7% at a depth of 0.11 m). The next test turns the
  // term on everywhere.
}

// The symplectic integrator (physics.integrator = "symplectic", DualSPHysics' predictor-corrector):
// the same tank passes the same checks as with Verlet.
TEST(StillWater, SymplecticStaysStillAndHydrostaticForOneSecond) {
  const StillRun r = runStill({"physics.integrator=symplectic"});
  expectStill(r);
  ASSERT_GE(r.fieldError.size(), 6u);
  for (const auto& [depth, e] : r.fieldError) EXPECT_LT(std::fabs(e), 0.03) << "pressure field at depth " << depth;
}

TEST(StillWater, TheFullDiffusionTermKeepsEveryParticleHydrostatic) {
  const StillRun r = runStill({"physics.density_diffusion_term=fourtakas_full"});
  expectStill(r);
  ASSERT_GE(r.particleError.size(), 6u);
  for (const auto& [depth, e] : r.particleError) EXPECT_LT(std::fabs(e), 0.03) << "particles at depth " << depth;
  for (const auto& [depth, e] : r.fieldError) EXPECT_LT(std::fabs(e), 0.03) << "pressure field at depth " << depth;
}

// mDBC walls (boundary.model = "mdbc", English et al. 2022, with DualSPHysics 5.4's pressure
// cloning; experimental): the same still water stays still and near hydrostatic, and no fluid
// particle ever goes below the floor's plane. Looser than DBC's bounds, as measured (2 threads, this
// tank 5 spacings wide): the fastest particle reaches 0.125 m/s (DBC: under 0.086), the pressure
// field is within 6.2% (DBC: 3%) and the energy rises 0.13% above its initial value (DBC: never).
// README "Physics" says so; the gradient extrapolation grows unstable here within a second.
TEST(StillWater, ModifiedDbcStaysStillAndNearHydrostatic) {
  const StillRun r = runStill({"boundary.model=mdbc"});
  EXPECT_LT(r.worstMedian, 0.01 * r.c) << "median speed";
  EXPECT_LT(r.worstMax, 0.1 * r.c) << "max speed";
  EXPECT_LT(r.worstSurface, 0.015 * 0.3) << "free surface";
  EXPECT_LE(r.worstEnergy, 3e-3 * std::fabs(r.e0)) << "mechanical energy rose above its initial value";
  ASSERT_GE(r.fieldError.size(), 6u);
  for (const auto& [depth, e] : r.fieldError) EXPECT_LT(std::fabs(e), 0.07) << "pressure field at depth " << depth;
  EXPECT_GT(r.lowest, 0.0) << "a fluid particle went below the floor's plane";
}

TEST(StillWater, ProbesReadTheDepthAndTheHydrostaticPressure) {
  const std::string out = (std::filesystem::temp_directory_path() / "ngrid_test_probes").string();
  std::filesystem::remove_all(out);
  RunArgs a;
  a.out = out;
  a.backend = "cpu";
  a.quiet = true;
  a.sets = {"run.end_time=0.2", "run.probe_interval=0.01"};
  // The scene of the test above, through a file: the run command reads probes from the scene.
  std::filesystem::create_directories(out);
  const std::string scenePath = out + "/still.toml";
  {
    std::ofstream f(scenePath);
    f << stillTank().sourceText;
  }
  a.scene = scenePath;
  ASSERT_EQ(runCommand(a, Comm::world(), "test"), 0);
  std::ifstream in(out + "/probes.csv");
  ASSERT_TRUE(in.good());
  std::string line, header;
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (line.rfind("time", 0) == 0) {
      header = line;
      continue;
    }
    std::vector<double> r;
    std::stringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) r.push_back(std::stod(cell));
    rows.push_back(r);
  }
  EXPECT_EQ(header, "time,H,P5,P10,P15,P20,P25");
  ASSERT_GE(rows.size(), 20u);
  const double dp = 0.02;
  for (const auto& r : rows) {
    ASSERT_EQ(r.size(), 7u);
    EXPECT_NEAR(r[1], 0.3, dp) << "height gauge at t = " << r[0];
    // The interior probes (a support, 0.07 m, or more under the surface: P5's kernel reaches above
    // it, where Shepard's interpolation is one-sided).
    for (int q = 1; q < 5; ++q) {
      const double depth = 0.05 * (q + 1), expect = 1000.0 * kG * depth;
      EXPECT_NEAR(r[2 + q], expect, 0.03 * expect) << "pressure at depth " << depth << ", t = " << r[0];
    }
  }
  std::filesystem::remove_all(out);
}

// A small dam break: a 0.1 x 0.05 x 0.2 m column (1,000 fluid particles at dp = 0.01 m) released in a
// 0.3 m long tank, 0.5 s.
Scene smallDamBreak() {
  return parseScene(
      "name = \"small_wcsph_dam\"\n[box]\nmin = [0.0, 0.0, 0.0]\nmax = [0.3, 0.05, 0.25]\n"
      "[[fluid]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.1, 0.05, 0.2]\n[physics]\nspacing = 0.01\n"
      "[run]\nend_time = 0.5\noutput_interval = 0.02\n[output]\nformat = \"none\"\n",
      "<small dam break>", {});
}

void damBreakLosesEnergyAndKeepsItsFluid(const std::string& name, const std::vector<std::string>& sets,
                                         bool recall, int passes = 1) {
  const std::string out = (std::filesystem::temp_directory_path() / name).string();
  std::filesystem::remove_all(out);
  std::filesystem::create_directories(out);
  const std::string scenePath = out + "/dam.toml";
  {
    std::ofstream f(scenePath);
    f << smallDamBreak().sourceText;
  }
  RunArgs a;
  a.sets = sets;
  a.scene = scenePath;
  a.out = out;
  a.backend = "cpu";
  a.quiet = true;
  ASSERT_EQ(runCommand(a, Comm::world(), "test"), 0);
  std::ifstream in(out + "/summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["physics"]["model"], "wcsph");
  EXPECT_EQ(j["neighbour_passes_per_step"], passes);
  const auto& series = j["series"];
  ASSERT_GE(series.size(), 20u);
  const double e0 = series[0]["total_energy"].get<double>();
  double peakKinetic = 0;
  for (const auto& p : series) {
    EXPECT_LE(p["total_energy"].get<double>(), e0 * 1.01) << "t = " << p["time"];
    EXPECT_EQ(p["escaped_fluid_particles"].get<long long>(), 0) << "t = " << p["time"];
    if (recall) EXPECT_GE(p["recall"].get<double>(), 0.99) << "t = " << p["time"];
    peakKinetic = std::max(peakKinetic, p["kinetic_energy"].get<double>());
  }
  // The column did collapse (a still column would pass the checks above), and the flow dissipates.
  EXPECT_GT(peakKinetic, 0.05 * e0);
  EXPECT_LT(series.back()["total_energy"].get<double>(), e0);
  std::filesystem::remove_all(out);
}

TEST(DamBreak, LosesEnergyKeepsItsFluidInsideAndItsNeighbours) {
  damBreakLosesEnergyAndKeepsItsFluid("ngrid_test_wcsph_dam", {}, true);
}

// mDBC (pressure cloning, symplectic) with DualSPHysics 5.4's penetration control keeps every fluid
// particle inside the same small dam break to 0.3 s; without the control fluid passes a wall plane
// from 0.20 s, 18 particles at 0.30 s (measured 2026-12-25; with Verlet 119 by 0.5 s, and Verlet with
// the control diverges, so it is refused). About 3 minutes of one core: two passes a step and mDBC's.
TEST(DamBreak, ModifiedDbcWithThePenetrationControlKeepsItsFluidInside) {
  damBreakLosesEnergyAndKeepsItsFluid("ngrid_test_wcsph_dam_nopen",
                                      {"boundary.model=\"mdbc\"", "physics.integrator=\"symplectic\"",
                                       "boundary.mdbc_no_penetration=true", "run.end_time=0.3",
                                       "run.output_interval=0.01"},
                                      false, 2);
}

}  // namespace
}  // namespace ngrid
