// ngrid run: set up a scene, step it, write snapshots, progress and summary.json.
#include <omp.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <stdexcept>

#include "commands.hpp"
#include "diagnostics.hpp"
#include "io/atomic_file.hpp"
#include "io/snapshot_writer.hpp"
#include "progress.hpp"
#include "simulation.hpp"
#include "summary.hpp"

namespace ngrid {
namespace {

std::atomic<int> gSignal{0};
extern "C" void onSignal(int sig) { gSignal.store(sig); }

}  // namespace

int runCommand(const RunArgs& a, const Comm& comm, const std::string& commandLine) {
  if (comm.size > 1)
    throw std::runtime_error("ngrid run on " + std::to_string(comm.size) +
                             " ranks: the slab decomposition is not built yet; run on 1 rank");
  if (a.threads < 0) throw std::runtime_error("--threads must be >= 1, got " + std::to_string(a.threads));
  if (a.threads > 0) omp_set_num_threads(a.threads);

  std::vector<std::string> sets = a.sets;
  if (a.steps >= 0) {
    if (a.steps == 0) throw std::runtime_error("--steps must be >= 1, got 0");
    sets.push_back("run.steps=" + std::to_string(a.steps));
  }
  Scene scene = a.scene.empty() ? defaultScene(sets) : loadSceneFile(a.scene, sets);
  io::ensureWritableDir(a.out);

  SimulationOptions opt;
  opt.backend = a.backend;
  opt.neighbors = a.neighbors;
  Simulation sim(scene, opt);
  const double dt = sim.physics().dt;
  const long total = scene.steps > 0 ? scene.steps : long(std::ceil(scene.endTime / dt - 1e-9));
  const long outputEvery = scene.outputInterval > 0 ? std::max(1L, long(std::llround(scene.outputInterval / dt))) : 0;

  std::unique_ptr<io::SnapshotWriter> writer;
  if (scene.format == "vtk") writer = io::makeVtkWriter(a.out, scene.name, comm);

  if (!a.quiet)
    std::printf("[ngrid] %s: %u particles, %s neighbours on %s, grid %s, dt = %.3g s, %ld steps, output every %ld\n",
                scene.name.c_str(), sim.particles(), sim.neighbors().c_str(), sim.solver().device().c_str(),
                dimsString(sim.dims()).c_str(), dt, total, outputEvery);

  std::vector<SeriesPoint> series;
  StageTimes times;
  double outputMs = 0, recallMin = 1.0, recallSum = 0;
  int recallCount = 0;
  double lastRecall = -1;
  std::string status = "completed";
  std::string error;

  auto output = [&](bool snapshot) {
    const auto t0 = std::chrono::steady_clock::now();
    HostState s = sim.fetch();
    double recall = -1;
    if (sim.isNgrid()) {
      recall = measureRecall(s, sim.stencil(), sim.params().h, scene.recallSamples).recall;
      if (recall < scene.recallThreshold && sim.relayout("recall", recall)) {
        s = sim.fetch();
        recall = sim.relayouts().back().recallAfter;
      }
      recallMin = std::min(recallMin, recall);
      recallSum += recall;
      ++recallCount;
      lastRecall = recall;
    }
    series.push_back({sim.step(), sim.time(), computeDiagnostics(s, sim.params()), recall});
    if (snapshot && writer) writer->write(s, {sim.step(), sim.time(), scene.sourceText});
    outputMs += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };

  std::signal(SIGTERM, onSignal);
  std::signal(SIGINT, onSignal);
  Progress progress(total, dt, a.progressSeconds, !a.quiet);
  const auto wall0 = std::chrono::steady_clock::now();
  try {
    output(true);
    while (sim.step() < total) {
      sim.advance();
      if (outputEvery > 0 && (sim.step() % outputEvery == 0 || sim.step() == total)) {
        StageTimes t = sim.solver().takeTimes();
        for (int s = 0; s < kStages; ++s) times.ms[s] += t.ms[s];
        times.steps += t.steps;
        output(true);
      }
      progress.update(sim.step(), lastRecall);
      if (gSignal.load() != 0) {
        status = gSignal.load() == SIGTERM ? "interrupted by SIGTERM" : "interrupted by SIGINT";
        output(true);
        break;
      }
    }
    if (outputEvery == 0) output(false);
  } catch (const std::exception& e) {
    status = "failed";
    error = e.what();
  }
  StageTimes t = sim.solver().takeTimes();
  for (int s = 0; s < kStages; ++s) times.ms[s] += t.ms[s];
  times.steps += t.steps;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  progress.update(sim.step(), lastRecall, true);

  nlohmann::json j = simulationJson(sim);
  j["status"] = status;
  if (!error.empty()) j["error"] = error;
  j["provenance"] = provenanceJson(commandLine);
  j["ranks"] = comm.size;
  j["threads"] = omp_get_max_threads();
  j["steps"] = sim.step();
  j["simulated_time_s"] = sim.time();
  j["wall_time_s"] = wall;
  j["ms_per_step"] = stageTimesJson(times, outputMs);
  j["recall"] = {{"min", recallCount ? recallMin : 1.0},
                 {"mean", recallCount ? recallSum / recallCount : 1.0},
                 {"measurements", recallCount},
                 {"samples_per_measurement", scene.recallSamples}};
  j["series"] = seriesJson(series);
  if (writer) j["snapshots"] = writer->files();
  writeJsonFile(a.out + "/summary.json", j);

  if (!error.empty()) throw std::runtime_error(error);
  if (!a.quiet)
    std::printf("[ngrid] %s after %ld steps in %.1f s (%.3f ms/step); summary in %s/summary.json\n", status.c_str(),
                sim.step(), wall, times.steps ? (times.ms[0] + times.ms[1] + times.ms[2]) / times.steps : 0.0,
                a.out.c_str());
  return status == "completed" ? 0 : 3;
}

}  // namespace ngrid
