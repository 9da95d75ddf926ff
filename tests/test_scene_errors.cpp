// Bad input gets an error that names the key, the value and the reason.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "io/atomic_file.hpp"
#include "io/series.hpp"
#include "src/scene.hpp"
#include "src/setup.hpp"
#include "src/simulation.hpp"

using namespace ngrid;

namespace {

// The paper's graphics SPH (its own keys: h, stiffness, viscosity, ...).
const char* kBase = R"(
[box]
min = [0.0, 0.0, 0.0]
max = [1.0, 1.0, 1.0]
[[fluid]]
min = [0.0, 0.0, 0.0]
max = [0.2, 0.2, 0.2]
[physics]
model = "mueller"
spacing = 0.02
)";

// The default model, weakly compressible SPH.
const char* kWcsph = R"(
[box]
min = [0.0, 0.0, 0.0]
max = [1.0, 1.0, 1.0]
[[fluid]]
min = [0.0, 0.0, 0.0]
max = [0.2, 0.2, 0.2]
[physics]
spacing = 0.02
)";

// Expects parseScene(text + overrides) to throw a message containing every fragment.
void expectError(const std::string& text, const std::vector<std::string>& sets, std::vector<std::string> fragments) {
  try {
    parseScene(text, "test.toml", sets);
    ADD_FAILURE() << "no error for " << (sets.empty() ? text : sets[0]);
  } catch (const std::exception& e) {
    const std::string m = e.what();
    for (const auto& f : fragments) EXPECT_NE(m.find(f), std::string::npos) << "message: " << m << "\nmissing: " << f;
  }
}

}  // namespace

TEST(SceneErrors, ValidBaseSceneParses) {
  const Scene s = parseScene(kBase, "test.toml", {});
  EXPECT_EQ(s.fluid.size(), 1u);
  EXPECT_DOUBLE_EQ(s.h, 0.04);
}

TEST(SceneErrors, MalformedTomlNamesTheLine) { expectError("[box\nmin = 1", {}, {"test.toml", "line 1"}); }

TEST(SceneErrors, UnknownKeyIsNamed) {
  expectError(std::string(kBase) + "viscosty = 3\n", {}, {"unknown key", "physics.viscosty"});
  expectError(kBase, {"run.stepz=3"}, {"unknown key", "run.stepz"});
  expectError(std::string(kBase) + "[extra]\na = 1\n", {}, {"unknown key", "extra"});
}

TEST(SceneErrors, WrongTypeIsNamed) {
  expectError(kBase, {"physics.spacing=\"small\""}, {"physics.spacing", "must be a number", "small"});
  expectError(kBase, {"run.steps=2.5"}, {"run.steps", "integer"});
  expectError(kBase, {"box.min=[0, 0]"}, {"box.min", "3 numbers"});
  expectError(kBase, {"run.neighbors=octree"}, {"run.neighbors", "grid", "stencil", "uniform", "octree"});
}

TEST(SceneErrors, ImpossibleValuesAreRejected) {
  expectError(kBase, {"physics.h=0"}, {"physics.h", "> 0", "0"});
  expectError(kBase, {"physics.h=-1"}, {"physics.h", "-1"});
  expectError(kBase, {"physics.spacing=-0.1"}, {"physics.spacing", "> 0", "-0.1"});
  expectError(kBase, {"physics.wall_damping=1.5"}, {"physics.wall_damping", "1.5"});
  expectError(std::string(kBase) + "[[fluid]]\nmin = [0.5, 0.5, 0.5]\nmax = [0.6, 0.6, 1.2]\n", {},
              {"fluid[1]", "outside the box", "axis 2"});
  expectError(kBase, {"stencil.rx=0"}, {"stencil.rx", "0"});
}

TEST(SceneErrors, TimeStepAboveTheBoundIsRejectedWithTheBound) {
  // h = 0.04, H = 0.2, c0 = 10 sqrt(2 g H) = 19.81 m/s: the bound is 0.25 h / c0 = 5.05e-4 s.
  expectError(kBase, {"physics.dt=0.001"}, {"physics.dt", "0.001", "0.25 h / c0", "0.000504"});
}

TEST(SceneErrors, MissingFileIsNamed) {
  EXPECT_THROW(
      {
        try {
          loadSceneFile("/nonexistent/scene.toml", {});
        } catch (const std::exception& e) {
          EXPECT_NE(std::string(e.what()).find("/nonexistent/scene.toml"), std::string::npos);
          throw;
        }
      },
      std::runtime_error);
}

TEST(SceneErrors, TooManyParticlesSaysHowManyFit) {
  const Scene s = parseScene(kBase, "test.toml", {"physics.spacing=0.0001", "physics.dt=1e-7"});
  try {
    Simulation sim(s, SimulationOptions{});
    ADD_FAILURE() << "8e9 particles were accepted";
  } catch (const std::exception& e) {
    const std::string m = e.what();
    EXPECT_TRUE(m.find("would fit") != std::string::npos || m.find("id range") != std::string::npos) << m;
  }
}

TEST(SceneErrors, UnwritableOutputFolderIsNamed) {
  const std::string file = std::filesystem::temp_directory_path() / "ngrid_not_a_folder";
  std::ofstream(file) << "x";
  try {
    io::ensureWritableDir(file + "/sub");
    ADD_FAILURE() << "a folder under a file was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
  }
  std::filesystem::remove(file);
}

TEST(SceneErrors, NonFiniteStateNamesTheStepAndParticle) {
  // A NaN that appears in the state (here planted in one particle's velocity) stops the run at the
  // next check with the step and the particle's id.
  Scene s = parseScene(kBase, "test.toml", {"run.check_every=5"});
  Simulation sim(s, SimulationOptions{});
  for (int i = 0; i < 5; ++i) sim.advance();
  HostState st = sim.fetch();
  std::size_t victim = 0;
  while (st.id[victim] != 42) ++victim;
  st.veld[victim].x = std::nanf("");
  sim.solver().load(st);
  try {
    for (int i = 0; i < 5; ++i) sim.advance();
    ADD_FAILURE() << "the NaN went unnoticed";
  } catch (const NonFiniteState& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("not finite at step 10"), std::string::npos) << m;
    EXPECT_NE(m.find("particle id "), std::string::npos) << m;
  }
}

TEST(SceneErrors, NonFiniteInputIsRejected) {
  expectError(kBase, {"physics.gravity=[0.0, 0.0, nan]"}, {"physics.gravity", "finite"});
  expectError(kBase, {"physics.viscosity=inf"}, {"physics.viscosity", "finite"});
}

TEST(SceneErrors, StiffnessSetsTheSoundSpeedOfTheTimeStepBound) {
  // k = 1e6 m^2/s^2 means c0 = 1000 m/s, and the default dt follows it; a dt above the bound is refused.
  const Scene s = parseScene(kBase, "test.toml", {"physics.stiffness=1e6"});
  const DerivedPhysics d = derivePhysics(s);
  EXPECT_DOUBLE_EQ(d.c0, 1000.0);
  EXPECT_LE(d.dt, 0.25 * d.h / d.c0);
  expectError(kBase, {"physics.stiffness=1e6", "physics.dt=1e-4"}, {"physics.dt", "0.25 h / c0"});
}

TEST(SceneErrors, TheDefaultModelIsWcsphWithItsDerivedConstants) {
  const Scene s = parseScene(kWcsph, "test.toml", {});
  EXPECT_EQ(s.model, kModelWcsph);
  const DerivedPhysics d = derivePhysics(s);
  EXPECT_TRUE(d.wcsph);
  EXPECT_NEAR(d.kh, std::sqrt(3.0) * 0.02, 1e-12);  // h = coefh sqrt(3) dp
  EXPECT_NEAR(d.h, 2 * d.kh, 1e-12);                // the support
  EXPECT_NEAR(d.c0, 20 * std::sqrt(9.81 * 0.2), 1e-9);
  EXPECT_NEAR(d.mass, 1000 * 0.02 * 0.02 * 0.02, 1e-12);
  EXPECT_EQ(d.boundaryLayers, 3);                   // ceil(2h/dp - 1/2) = ceil(2.96)
  EXPECT_EQ(d.dt, 0.0);                             // variable
  EXPECT_TRUE(s.stencil.derived);
  EXPECT_EQ(s.stencil.rx, 6);                       // ceil(3.46 + the measured margin)
}

TEST(SceneErrors, KeysOfTheOtherModelAreNamedAsSuch) {
  expectError(kWcsph, {"physics.stiffness=1e6"}, {"physics.stiffness", "mueller", "only"});
  expectError(kWcsph, {"physics.h=0.04"}, {"physics.h", "mueller"});
  expectError(kBase, {"physics.coefh=1.2"}, {"physics.coefh", "wcsph", "only"});
  expectError(std::string(kBase) + "[boundary]\nlayers = 3\n", {}, {"boundary", "wcsph"});
}

TEST(SceneErrors, ImpossibleWcsphValuesAreRejected) {
  expectError(kWcsph, {"physics.kernel=gaussian"}, {"physics.kernel", "wendland", "gaussian"});
  expectError(kWcsph, {"physics.cfl=1.5"}, {"physics.cfl", "1.5"});
  expectError(kWcsph, {"physics.coefh=10"}, {"physics.coefh", "10"});
  expectError(kWcsph, {"physics.density_diffusion=-0.1"}, {"physics.density_diffusion", "-0.1"});
  expectError(kWcsph, {"physics.verlet_steps=0"}, {"physics.verlet_steps", "0"});
  expectError(kWcsph, {"physics.gravity=[1.0, 0.0, -9.81]"}, {"physics.density_diffusion_term", "gravity"});
  expectError(kWcsph, {"boundary.faces=[\"x-\", \"w+\"]"}, {"boundary.faces", "w+"});
  expectError(kWcsph, {"boundary.faces=[\"x-\", \"x-\"]"}, {"boundary.faces", "twice"});
  expectError(kWcsph, {"physics.dt=0.01"}, {"physics.dt", "h / c0"});
  expectError(kWcsph, {"physics.density_out_min=700"}, {"physics.density_out_max", "both"});
  expectError(kWcsph, {"physics.density_out_min=1100", "physics.density_out_max=1300"},
              {"physics.density_out_min", "1100", "rest density"});
  expectError(kBase, {"physics.density_out_min=700", "physics.density_out_max=1300"},
              {"physics.density_out_min", "wcsph", "only"});
}

TEST(SceneErrors, AStencilShorterThanTheSupportIsRefused) {
  // 2h = 3.46 spacings: a radius of 3 misses neighbours even on a perfect lattice.
  expectError(kWcsph, {"stencil.rx=3"}, {"stencil.rx", "3", "support"});
  EXPECT_NO_THROW(parseScene(kWcsph, "test.toml", {"stencil.rx=4", "stencil.ry=4", "stencil.rz=4"}));
}

TEST(SceneErrors, BoundaryLayersThinnerThanTheSupportAreRefusedUnlessAllowed) {
  expectError(kWcsph, {"boundary.mdbc_no_penetration=true"},
              {"boundary.mdbc_no_penetration", "applies to boundary.model = \"mdbc\" only"});
  expectError(kWcsph, {"boundary.model=\"mdbc\"", "boundary.mdbc_no_penetration=true"},
              {"boundary.mdbc_no_penetration needs physics.integrator = \"symplectic\"", "\"verlet\""});
  EXPECT_TRUE(parseScene(kWcsph, "test.toml",
                         {"boundary.model=\"mdbc\"", "boundary.mdbc_no_penetration=true", "physics.integrator=\"symplectic\""})
                  .mdbcNoPenetration);
  expectError(kWcsph, {"boundary.layers=1"}, {"boundary.layers = 1", "support", "boundary.allow_thin"});
  EXPECT_EQ(derivePhysics(parseScene(kWcsph, "test.toml", {"boundary.layers=1", "boundary.allow_thin=true"})).boundaryLayers, 1);
}

TEST(SceneErrors, SolidsAndProbesAreChecked) {
  const std::string solid = std::string(kWcsph) + "[[solid]]\nmin = [0.5, 0.5, 0.0]\nmax = [0.6, 1.6, 0.5]\n";
  expectError(solid, {}, {"solid[0]", "outside the box", "axis 1"});
  // Above an open top (the default faces) a solid may rise out of the tank; under a lid it may not.
  const std::string tall = std::string(kWcsph) + "[[solid]]\nmin = [0.5, 0.5, 0.0]\nmax = [0.6, 0.6, 1.5]\n";
  EXPECT_NO_THROW(parseScene(tall, "test.toml", {}));
  expectError(tall, {"boundary.faces=[\"x-\", \"x+\", \"y-\", \"y+\", \"z-\", \"z+\"]"}, {"solid[0]", "outside the box", "axis 2"});
  // A solid over the whole fluid block leaves no fluid: refused when the scene is filled.
  const Scene s = parseScene(std::string(kWcsph) + "[[solid]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.3, 0.3, 0.3]\n", "t", {});
  try {
    Simulation sim(s, SimulationOptions{});
    ADD_FAILURE() << "a solid covering the fluid was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("no room for fluid"), std::string::npos) << e.what();
  }
  const std::string probe = std::string(kWcsph) + "[[probe]]\nname = \"P 1\"\nkind = \"pressure\"\nposition = [0.1, 0.1, 0.1]\n";
  expectError(probe, {}, {"probe[0].name", "P 1"});
  const std::string twice = std::string(kWcsph) +
                            "[[probe]]\nname = \"A\"\nkind = \"height\"\nposition = [0.1, 0.1, 0.0]\n"
                            "[[probe]]\nname = \"A\"\nkind = \"pressure\"\nposition = [0.1, 0.1, 0.1]\n";
  expectError(twice, {}, {"probe[1].name", "\"A\"", "another probe"});
  const std::string outside = std::string(kWcsph) + "[[probe]]\nname = \"A\"\nkind = \"pressure\"\nposition = [2.0, 0.1, 0.1]\n";
  expectError(outside, {}, {"probe[0].position", "outside the box"});
  expectError(std::string(kBase) + "[[probe]]\nname = \"A\"\nkind = \"height\"\nposition = [0.1, 0.1, 0.0]\n", {},
              {"probe", "wcsph"});
}

TEST(SceneErrors, OverlappingFluidBlocksAreRefused) {
  expectError(std::string(kWcsph) + "[[fluid]]\nmin = [0.1, 0.1, 0.1]\nmax = [0.3, 0.3, 0.3]\n", {},
              {"fluid[1]", "overlaps fluid[0]"});
}

TEST(SceneErrors, AnAbsurdLatticeIsRefusedBeforeAnyLoop) {
  // spacing 1e-9 m in a 1 m box: float positions cannot resolve it, refused when parsed.
  expectError(kWcsph, {"physics.spacing=1e-9"}, {"physics.spacing", "1e-09", "float resolution", "100000"});
  // The same lattice past the parser: 1e9 points per axis, about 1.3e26 with the walls; three such
  // counts multiplied in 64 bits wrap (issue 12 saw 4,007,528,410,413,793,280). The count is checked
  // in floating point first, so the refusal is immediate and gives the true size.
  Scene s = parseScene(kWcsph, "test.toml", {});
  s.spacing = 1e-9;
  try {
    countParticles(s, derivePhysics(s), std::size_t(-1));
    ADD_FAILURE() << "1e27 particles were accepted";
  } catch (const std::exception& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("id range"), std::string::npos) << m;
    EXPECT_NE(m.find("e+2"), std::string::npos) << m;  // about 8e24 (one block), not a wrapped count
  }
  // A huge tank on its float resolution: 1e15 particles, refused by the id range with the count.
  const std::string big = R"(
[box]
min = [0.0, 0.0, 0.0]
max = [1000.0, 1000.0, 1000.0]
[[fluid]]
min = [0.0, 0.0, 0.0]
max = [1000.0, 1000.0, 1000.0]
[physics]
spacing = 0.01
)";
  try {
    Simulation sim(parseScene(big, "test.toml", {}), SimulationOptions{});
    ADD_FAILURE() << "1e15 particles were accepted";
  } catch (const std::exception& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("id range"), std::string::npos) << m;
    EXPECT_NE(m.find("1e+15"), std::string::npos) << m;
  }
}

TEST(SceneErrors, TheMemoryCheckSeesTheTrueCountBeforeAnyLoop) {
  // 1200^3 = 1.7e9 points (under the id range) against room for a million: refused from the count
  // in double at once, not after counting 1.7e9 points one by one (seconds).
  Scene s = parseScene(kBase, "test.toml", {});
  s.spacing = 0.2 / 1200;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    countParticles(s, DerivedPhysics{false}, 1000000);
    ADD_FAILURE() << "1.7e9 particles fitted in room for 1e6";
  } catch (const std::exception& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("1.728e+09 particles do not fit"), std::string::npos) << m;
    EXPECT_NE(m.find("1000000 would fit"), std::string::npos) << m;
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.5);
  // The bound before the loop is the true count without solids: a scene that fits exactly passes.
  s.spacing = 0.02;
  EXPECT_EQ(countParticles(s, DerivedPhysics{false}, 1000).total(), 1000u);
  EXPECT_THROW(countParticles(s, DerivedPhysics{false}, 999), std::runtime_error);
  // WCSPH: the walls and solids are counted exactly before the loop too.
  Scene w = parseScene(std::string(kWcsph) + "[[solid]]\nmin = [0.5, 0.5, 0.0]\nmax = [0.7, 0.7, 0.4]\n", "t", {});
  const DerivedPhysics dw = derivePhysics(w);
  const std::size_t n = countParticles(w, dw, std::size_t(-1)).total();
  EXPECT_EQ(countParticles(w, dw, n).total(), n);
  try {
    countParticles(w, dw, n - 1);
    ADD_FAILURE() << "one particle too many fitted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("would fit"), std::string::npos) << e.what();
  }
}

TEST(SceneErrors, AMuellerRadiusFarAboveTheSpacingIsRefusedBeforeTheMassLoop) {
  // h = 10 m at dp = 0.02 m: the lattice sum for the mass would take (2 h / dp)^3 = 1.25e8 points
  // (issue 12: parsing hung); refused at once, with the range in spacings and in metres.
  const auto t0 = std::chrono::steady_clock::now();
  expectError(kBase, {"physics.h=10"}, {"physics.h", "(1, 16] spacings", "0.32 m", "got 10 m", "500 spacings"});
  expectError(kBase, {"physics.h=1e-30"}, {"physics.h", "(1, 16]", "1e-30"});
  expectError(kBase, {"physics.h=0.02"}, {"physics.h", "0.02"});  // one spacing: no neighbour
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.5);
  // The widest accepted radius derives its mass quickly and sensibly (about rho0 dp^3).
  const DerivedPhysics d = derivePhysics(parseScene(kBase, "test.toml", {"physics.h=0.32"}));
  EXPECT_NEAR(d.mass, 1000 * 0.02 * 0.02 * 0.02, 1e-4);
}

TEST(SceneErrors, ASceneThatIsNotARegularFileOrTooLargeIsRefused) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "ngrid_scene_files_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  auto message = [](const std::string& path) {
    try {
      loadSceneFile(path, {});
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  // /dev/zero never ends (read until bad_alloc), a FIFO blocks the open: both refused unread.
  EXPECT_NE(message("/dev/zero").find("/dev/zero: is a device, not a regular file"), std::string::npos)
      << message("/dev/zero");
  const std::string fifo = (dir / "scene.fifo").string();
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NE(message(fifo).find("is a FIFO, not a regular file"), std::string::npos) << message(fifo);
  EXPECT_NE(message(dir.string()).find("is a directory"), std::string::npos) << message(dir.string());
  // A regular file over 16 MiB: refused by its size, before it is read.
  const std::string large = (dir / "large.toml").string();
  {
    std::ofstream out(large);
    out << "name = \"x\"\n" << std::string((16u << 20), '#') << "\n";
  }
  EXPECT_NE(message(large).find("over the 16 MiB"), std::string::npos) << message(large);
  // At the cap it is read (and parsed: a comment of 16 MiB less the first line).
  {
    std::ofstream out(large, std::ios::trunc);
    out << kBase << "#" << std::string((16u << 20) - std::strlen(kBase) - 2, '#') << "\n";
  }
  EXPECT_EQ(std::filesystem::file_size(large), std::uintmax_t(16) << 20);
  EXPECT_EQ(message(large), "accepted");
  std::filesystem::remove_all(dir);
}

TEST(SceneErrors, EveryFloatMustFitAFloat) {
  // Finite as a double, inf as a float (issue 12: a NaN checkpoint, exit 0).
  expectError(kWcsph, {"physics.gravity=[1e39, 0.0, 0.0]"}, {"physics.gravity", "finite as a float", "3.40282e+38"});
  expectError(kWcsph, {"run.end_time=1e300"}, {"run.end_time", "finite as a float"});
  expectError(kWcsph, {"run.output_interval=1e300"}, {"run.output_interval", "finite as a float"});
  expectError(kWcsph, {"run.checkpoint_interval=1e300"}, {"run.checkpoint_interval", "finite as a float"});
  expectError(kWcsph, {"box.max=[1.0, 1.0, 1e39]"}, {"box.max", "finite as a float"});
  // Under a float's smallest normal it would be flushed to 0.
  expectError(kWcsph, {"run.probe_interval=1e-40"}, {"run.probe_interval", "flushes it to 0", "1e-40"});
  expectError(kWcsph, {"box.min=[1e-300, 0.0, 0.0]"}, {"box.min", "flushes it to 0"});
}

TEST(SceneErrors, PhysicalValuesOutsideTheirRangeAreRefusedWithTheRange) {
  // Issue 12's "completed after 0 steps": each now refused by name, with its range.
  expectError(kWcsph, {"run.end_time=1e30"}, {"run.end_time = 1e+30 s", "needs about", "steps, more than 1000000000"});
  expectError(kBase, {"physics.dt=1e-300"}, {"physics.dt", "at least 1e-12 s", "1e-300"});
  expectError(kWcsph, {"physics.dt=1e-13"}, {"physics.dt", "1e-12", "1e-13"});
  expectError(kWcsph, {"physics.sound_speed=1e300"}, {"physics.sound_speed", "(0, 100000] m/s", "1e+300"});
  expectError(kWcsph, {"physics.sound_speed=-1"}, {"physics.sound_speed", "-1"});
  expectError(kWcsph, {"physics.sound_speed=1"}, {"sound speed c0 = 1 m/s", "physics.sound_speed", "flow's speed"});
  expectError(kWcsph, {"physics.coefsound=1e6"}, {"c0 = ", "physics.coefsound", "exceeds 100000"});
  expectError(kBase, {"physics.stiffness=1e12"}, {"sqrt(physics.stiffness)", "exceeds 100000"});
  expectError(kWcsph, {"physics.gravity=[0.0, 0.0, -1e20]"}, {"physics.gravity", "at most 1000 m/s^2", "1e+20"});
  expectError(kWcsph, {"physics.rest_density=1e9"}, {"physics.rest_density", "[0.01, 100000] kg/m^3", "1e+09"});
  expectError(kWcsph, {"physics.rest_density=0"}, {"physics.rest_density", "0"});
  expectError(kWcsph, {"physics.alpha=5"}, {"physics.alpha", "[0, 1]", "5"});
  expectError(kBase, {"physics.mass=1"}, {"physics.mass", "factor 10", "0.008 kg", "got 1"});
  expectError(kBase, {"physics.viscosity=1e6"}, {"physics.viscosity = 1e+06 Pa s", "0.125 kh^2 / nu", "unstable"});
  expectError(kWcsph, {"physics.viscosity_model=laminar", "physics.kinematic_viscosity=10"},
              {"physics.kinematic_viscosity = 10", "0.125 kh^2 / nu"});
  expectError(kWcsph, {"physics.spacing=1e-6"}, {"physics.spacing", "float resolution"});
  // The fluid must not start faster than sound.
  expectError(std::string(kWcsph) + "[[fluid]]\nmin = [0.5, 0.5, 0.5]\nmax = [0.6, 0.6, 0.6]\nvelocity = [100.0, 0.0, 0.0]\n",
              {}, {"flow's speed 100 m/s", "velocities"});
  // Inside the ranges: the tests' own values and the README defaults pass.
  EXPECT_NO_THROW(parseScene(kWcsph, "test.toml", {"physics.sound_speed=100000", "physics.dt=1e-7", "run.end_time=0.01"}));
  EXPECT_NO_THROW(parseScene(kWcsph, "test.toml", {"physics.alpha=0.5", "physics.gravity=[0.0, 0.0, -1000.0]"}));
  EXPECT_NO_THROW(parseScene(kBase, "test.toml", {"physics.viscosity=4.0", "physics.mass=0.008"}));
}

TEST(SceneErrors, IntegersAreRangeCheckedBeforeTheyAreNarrowed) {
  // Issue 12: 4294967300 became 4, 4294967296 was reported as "got 0".
  expectError(kWcsph, {"stencil.rx=4294967300"}, {"stencil.rx", "[1, 16]", "got 4294967300"});
  expectError(kWcsph, {"run.check_every=4294967296"}, {"run.check_every", "[1, 1000000000]", "got 4294967296"});
  expectError(kWcsph, {"run.steps=4294967296"}, {"run.steps", "[0, 1000000000]", "got 4294967296"});
  expectError(kWcsph, {"physics.verlet_steps=4294967336"}, {"physics.verlet_steps", "[1, 100000]", "4294967336"});
  expectError(kWcsph, {"boundary.layers=-4294967293"}, {"boundary.layers", "[1, 16]", "-4294967293"});
  expectError(kWcsph, {"grid.recall_samples=4294969344"}, {"grid.recall_samples", "4294969344"});
  expectError(kWcsph, {"grid.relayout_check_every=-1"}, {"grid.relayout_check_every", "-1"});
  expectError(kWcsph, {"gpu.sort_rounds=4294967300"}, {"gpu.sort_rounds", "[0, 64]", "4294967300"});
  EXPECT_EQ(parseScene(kWcsph, "test.toml", {"run.steps=1000000000"}).steps, 1000000000L);
}

TEST(SceneErrors, ANameThatCannotNameFilesIsRefusedWithTheCharacter) {
  // Issue 20: a NUL cut every file name short, "." hid every file, a '/' left the folder.
  expectError(kWcsph, {"name=\"a\\u0000b\""}, {"name \"a\\x00b\"", "U+0000 (NUL", "position 2"});
  expectError(kWcsph, {"name=\"a\\u001bb\""}, {"U+001B (ESC"});
  expectError(kWcsph, {"name=\"a\\tb\""}, {"U+0009 (TAB"});
  expectError(kWcsph, {"name=\"a/b\""}, {"'/' (a path separator)"});
  expectError(kWcsph, {"name=\"a\\\\b\""}, {"'\\' (a path separator)"});
  expectError(kWcsph, {"name=\"a b\""}, {"' ' (a space)"});
  expectError(kWcsph, {"name=\"a&b\""}, {"'&'"});
  expectError(kWcsph, {"name=\"\\u00e9\""}, {"the byte 0xC3 (not ASCII)", "position 1"});
  for (const char* dots : {".", "..", ".hidden"})
    expectError(kWcsph, {std::string("name=\"") + dots + "\""}, {"starts with '.'", "hidden"});
  expectError(kWcsph, {"name=\"\""}, {"name must not be empty"});
  for (const char* ok : {"dam_break", "P10", "run-2.v3", "a.b.c"})
    EXPECT_EQ(parseScene(kWcsph, "test.toml", {std::string("name=\"") + ok + "\""}).name, ok);
}

TEST(SceneErrors, TheLongestSnapshotFileNameHasTheWidestStepRankAndTemporarySuffix) {
  // Checked against NAME_MAX before a run writes anything (src/run_command.cpp).
  const std::string wide = std::to_string(std::numeric_limits<long>::max());
  const std::string pid = std::to_string(std::numeric_limits<pid_t>::max());
  EXPECT_EQ(io::longestSnapshotFileName("s", OutputFormat::Vtk, 1), "s_" + wide + ".vtp.tmp" + pid);
  EXPECT_EQ(io::longestSnapshotFileName("s", OutputFormat::Vtk, 12), "s_" + wide + "_r11.vtp.tmp" + pid);
  EXPECT_EQ(io::longestSnapshotFileName("s", OutputFormat::Hdf5, 4), "s_" + wide + ".xmf.tmp" + pid);
  EXPECT_EQ(io::longestSnapshotFileName("s", OutputFormat::None, 4), "");
  // Every name a writer makes is at most as long.
  EXPECT_LE(io::temporaryPath(io::stepFileName("s", 123456789, "_r11.vtp")).size(),
            io::longestSnapshotFileName("s", OutputFormat::Vtk, 12).size());
}

TEST(SceneErrors, ARunShorterThanOneStepIsRefused) {
  // Issue 20: end_time = 1e-30 ran 0 steps and reported "completed".
  expectError(kWcsph, {"run.end_time=1e-30"}, {"run.end_time = 1e-30 s", "shorter than one time step", "variable step"});
  expectError(kBase, {"physics.dt=1e-4", "run.end_time=5e-5"}, {"run.end_time = 5e-05 s", "0.0001 s"});
  EXPECT_NO_THROW(parseScene(kBase, "test.toml", {"physics.dt=1e-4", "run.end_time=1e-4"}));
  EXPECT_NO_THROW(parseScene(kWcsph, "test.toml", {"run.end_time=1e-30", "run.steps=1"}));  // steps decide
}

TEST(SceneErrors, ZeroIsNotTheDefaultOfAKeyLeftOut) {
  // Issue 20: 0 silently meant "derived"; leaving the key out derives it.
  expectError(kBase, {"physics.mass=0"}, {"physics.mass must be > 0", "leave it out", "got 0"});
  expectError(kBase, {"physics.stiffness=0"}, {"physics.stiffness must be > 0", "c0^2"});
  expectError(kBase, {"physics.viscosity=0"}, {"physics.viscosity must be > 0", "5e-4 rho0 h c0"});
  expectError(kWcsph, {"boundary.layers=0"}, {"boundary.layers must be in [1, 16]", "leave it out", "got 0"});
  EXPECT_EQ(derivePhysics(parseScene(kWcsph, "test.toml", {})).boundaryLayers, 3);
  EXPECT_GT(derivePhysics(parseScene(kBase, "test.toml", {})).mass, 0);
}

TEST(SceneErrors, AtomicFileLeavesNothingOnFailure) {
  const std::string dir = std::filesystem::temp_directory_path() / "ngrid_atomic_test";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/out.txt";
  std::filesystem::remove(path);
  {
    io::AtomicFile f(path);
    f.write(std::string("partial"));
    EXPECT_TRUE(std::filesystem::exists(f.tempPath()));
    // destroyed without commit: as a crash or a full disk would leave it
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  {
    io::AtomicFile f(path);
    f.write(std::string("complete"));
    f.commit();
  }
  EXPECT_TRUE(std::filesystem::exists(path));
  std::filesystem::remove_all(dir);
}
