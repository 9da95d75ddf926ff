// The scene files of scenes/ that stand for something built in: scenes/dam_break.toml is the
// embedded default (src/scene_text.cpp), key for key and particle for particle, so that a user who
// copies it to change one key starts from what `ngrid run` runs; scenes/dam_break_fine.toml is the
// same dam break at a finer spacing.
#include <gtest/gtest.h>

#include <string>

#include "src/scene.hpp"
#include "src/simulation.hpp"
#include "test_util.hpp"

using namespace ngrid;

namespace {

std::string sceneFile(const std::string& name) { return test::testDataPath("../scenes/" + name); }

// Every key the default scene sets, and those a file might set without the default doing so.
void expectSameScene(const Scene& a, const Scene& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.boxMin, b.boxMin);
  EXPECT_EQ(a.boxMax, b.boxMax);
  ASSERT_EQ(a.fluid.size(), b.fluid.size());
  for (std::size_t i = 0; i < a.fluid.size(); ++i) {
    EXPECT_EQ(a.fluid[i].min, b.fluid[i].min);
    EXPECT_EQ(a.fluid[i].max, b.fluid[i].max);
    EXPECT_EQ(a.fluid[i].velocity, b.fluid[i].velocity);
  }
  EXPECT_EQ(a.solids.size(), b.solids.size());
  EXPECT_EQ(a.probes.size(), b.probes.size());
  EXPECT_EQ(a.model, b.model);
  EXPECT_EQ(a.spacing, b.spacing);
  EXPECT_EQ(a.kernel, b.kernel);
  EXPECT_EQ(a.boundaryFaces, b.boundaryFaces);
  EXPECT_EQ(a.boundaryLayers, b.boundaryLayers);
  EXPECT_EQ(a.endTime, b.endTime);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.outputInterval, b.outputInterval);
  EXPECT_EQ(a.neighbors, b.neighbors);
  EXPECT_EQ(a.format, b.format);
  EXPECT_EQ(a.checkpointInterval, b.checkpointInterval);
}

}  // namespace

TEST(SceneFiles, DamBreakFileIsTheEmbeddedDefault) {
  const Scene def = defaultScene();
  const Scene file = loadSceneFile(sceneFile("dam_break.toml"), {});
  expectSameScene(def, file);
  Simulation a(def, SimulationOptions{});
  Simulation b(file, SimulationOptions{});
  EXPECT_EQ(a.particles(), b.particles());
}

TEST(SceneFiles, FineDamBreakIsTheDefaultAtASmallerSpacing) {
  const Scene fine = loadSceneFile(sceneFile("dam_break_fine.toml"), {});
  Scene def = defaultScene({"name=dam_break_fine", "physics.spacing=0.02"});
  expectSameScene(def, fine);
  EXPECT_LT(fine.spacing, defaultScene().spacing);
}

namespace ngrid {
namespace {

// A restart names the keys its scene changes (src/run_checkpoints.cpp), so they are found exactly:
// values that differ, keys one text lacks, arrays of tables by index; formatting does not count.
TEST(SceneText, KeysDifferingBetweenTwoTexts) {
  const std::string a = "name = \"a\"\n[physics]\nspacing = 0.02\n[run]\nsteps = 10\n[[fluid]]\nmin = [0, 0, 0]\n"
                        "max = [1, 1, 1]\n[[fluid]]\nmin = [2, 0, 0]\nmax = [3, 1, 1]\n";
  EXPECT_TRUE(sceneKeysDiffering(a, a).empty());
  const std::string same = "name = \"a\"  # a comment\n\n[run]\nsteps = 10\n[physics]\nspacing = 0.020\n[[fluid]]\n"
                           "min = [0, 0, 0]\nmax = [1, 1, 1]\n[[fluid]]\nmin = [2, 0, 0]\nmax = [3, 1, 1]\n";
  EXPECT_TRUE(sceneKeysDiffering(a, same).empty());
  const std::string b = "name = \"a\"\n[physics]\nspacing = 0.01\nalpha = 0.1\n[run]\nsteps = 10\n[[fluid]]\n"
                        "min = [0, 0, 0]\nmax = [1, 1, 1]\n[[fluid]]\nmin = [2, 0, 0]\nmax = [3, 2, 1]\n";
  EXPECT_EQ(sceneKeysDiffering(a, b), (std::vector<std::string>{"fluid[1].max", "physics.spacing", "physics.alpha"}));
  EXPECT_EQ(sceneKeysDiffering(a, "name = ").size(), 1u);
}

}  // namespace
}  // namespace ngrid
