// CUDA errors become exceptions that name the call, the file and the line; running out of GPU
// memory says how many particles would fit.
#include <gtest/gtest.h>

#include <cstdlib>
#include <functional>
#include <stdexcept>
#include <string>

#include "gpu_test_util.hpp"
#include "src/scene.hpp"
#include "src/simulation.hpp"

namespace ngrid::gputest {
namespace {

std::string messageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST_F(GpuTest, LaunchErrorBecomesExceptionNamingCallFileAndLine) {
  const std::string m = messageOf([] { cuda::triggerErrorForTest(0); });
  ASSERT_FALSE(m.empty()) << "no exception";
  EXPECT_NE(m.find("tooLargeBlock"), std::string::npos) << m;
  EXPECT_NE(m.find("cuda_backend.cu:"), std::string::npos) << m;
  // The error's name and text from the runtime (drivers differ on which one an oversized block gets).
  EXPECT_NE(m.find(": cudaError"), std::string::npos) << m;
  EXPECT_NE(m.find("CUDA error: launch of tooLargeBlock failed at "), std::string::npos) << m;
  // The error is cleared: the device still works.
  Simulation sim(defaultScene(), SimulationOptions{"cuda", "", 0, -1});
  sim.advance();
  EXPECT_EQ(sim.solver().firstBadCell(), -1);
}

TEST_F(GpuTest, BadDeviceIndexIsAnError) {
  const std::string m = messageOf([] { makeNgridBackend(BackendKind::Cuda, 999); });
  EXPECT_NE(m.find("device 999"), std::string::npos) << m;
}

TEST_F(GpuTest, OutOfMemorySaysHowManyParticlesFit) {
  const std::size_t cells = std::size_t(1) << 38;  // 2.7e11 cells: about 20 TB
  const std::string m = messageOf([&] { cuda::probeNgridAllocation(0, cells); });
  ASSERT_FALSE(m.empty()) << "no exception";
  EXPECT_NE(m.find("out of GPU memory"), std::string::npos) << m;
  EXPECT_NE(m.find("particles would fit"), std::string::npos) << m;
  EXPECT_NE(m.find(std::to_string(cells)), std::string::npos) << m;
  // A size that fits allocates.
  EXPECT_NO_THROW(cuda::probeNgridAllocation(0, std::size_t(1) << 20));
}

// The tuning that the scene keys gpu.gather, gpu.exact_kernel and gpu.sort_rounds set: a value the kernels do not take
// is an error naming the key and the value; the bounds themselves are taken; the CPU backend ignores
// it; and the environment no longer configures anything.
TEST_F(GpuTest, BadTuningIsAnErrorNamingTheKeyAndValue) {
  auto invalid = [](const GpuTuning& t) -> std::string {
    try {
      makeNgridBackend(BackendKind::Cuda, 0, t);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  for (const char* gather : {"tiled3", "", "Tiled"}) {
    GpuTuning t;
    t.gather = gather;
    const std::string m = invalid(t);
    EXPECT_NE(m.find("gpu.gather"), std::string::npos) << "gather \"" << gather << "\": " << m;
    EXPECT_NE(m.find("\"" + std::string(gather) + "\""), std::string::npos) << m;
    EXPECT_NO_THROW(makeNgridBackend(BackendKind::Cpu, 0, t));
  }
  {
    GpuTuning t;
    t.exactKernel = "fast";
    const std::string m = invalid(t);
    EXPECT_NE(m.find("gpu.exact_kernel"), std::string::npos) << m;
    EXPECT_NE(m.find("\"fast\""), std::string::npos) << m;
  }
  {
    GpuTuning t;
    t.staging = "rings";
    const std::string m = invalid(t);
    EXPECT_NE(m.find("staging"), std::string::npos) << m;
    EXPECT_NE(m.find("\"rings\""), std::string::npos) << m;
  }
  for (int rounds : {-1, kMaxTranspositionRounds + 1}) {
    GpuTuning t;
    t.transpositionRounds = rounds;
    const std::string m = invalid(t);
    EXPECT_NE(m.find("gpu.sort_rounds"), std::string::npos) << "rounds " << rounds << ": " << m;
    EXPECT_NE(m.find("got " + std::to_string(rounds)), std::string::npos) << m;
  }
  for (const char* gather : {"tiled", "tiled1", "tiled4", "direct"})
    for (int rounds : {0, kMaxTranspositionRounds})
      for (const char* staging : {"auto", "ring", "stream"}) {
        GpuTuning t;
        t.gather = gather;
        t.transpositionRounds = rounds;
        t.staging = staging;
        EXPECT_EQ(invalid(t), "") << gather << ", " << rounds << " rounds, staging " << staging;
      }
  ASSERT_EQ(setenv("NGRID_CUDA_GATHER", "bogus", 1), 0);
  ASSERT_EQ(setenv("NGRID_CUDA_SORT_ROUNDS", "-5", 1), 0);
  const std::string m = invalid(GpuTuning{});
  unsetenv("NGRID_CUDA_GATHER");
  unsetenv("NGRID_CUDA_SORT_ROUNDS");
  EXPECT_EQ(m, "") << "the environment reached the kernels";
}

TEST_F(GpuTest, LoadOfMismatchedGridIsAnError) {
  auto gpu = makeNgridBackend(BackendKind::Cuda, 0);
  HostState s;
  s.dims = {4, 4, 4};
  s.resize(10);
  EXPECT_THROW(gpu->load(s), std::logic_error);
  EXPECT_THROW(gpu->sortLines(3, 0, 1), std::invalid_argument);
}

}  // namespace
}  // namespace ngrid::gputest
