// ngrid run: set up a scene, step it, write snapshots, checkpoints, progress and summary.json, on
// one rank or on P ranks (one Z slab each; rank 0 prints and writes the summary).
//
// The loop: set-up (collective: every rank fails or none), output at step 0, then per step
// advance() (collective on P ranks), an output every run.output_interval of simulated time (RunOutputs), the probes (RunProbes), a checkpoint
// on its cadence (RunCheckpoints), the progress line, and the signal check (SignalWatch; also once
// before the first step, for a signal that came during set-up). Errors:
// on one rank every error ends the loop and the summary is still written; on P ranks the same holds
// for collective errors (CollectiveError, thrown by every rank together), while any other exception
// reaches main, which prints it and calls MPI_Abort.
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "commands.hpp"
#include "io/atomic_file.hpp"
#include "io/output_dir.hpp"
#include "io/series.hpp"
#include "mpi/collective.hpp"
#include "ngrid_solver.hpp"
#include "progress.hpp"
#include "run_checkpoints.hpp"
#include "run_output.hpp"
#include "run_probes.hpp"
#include "signals.hpp"
#include "simulation.hpp"
#include "summary.hpp"

namespace ngrid {
namespace {

constexpr long kMaxSteps = 1000000000;  // as src/scene_reader.hpp kMaxRunSteps (run.steps, end_time / dt)
constexpr int kMaxThreads = 1024;

// The layers of the tank's lattice along z (the box's and its wall layers): the grid of a tank
// with void cells has exactly these, one without as many or fewer. A higher --min-layers makes every
// layer of the grid thinner than the fluid's and loses neighbours.
long tankLayers(const Scene& s) {
  const DerivedPhysics d = derivePhysics(s);
  long n = long(std::floor((s.boxMax[2] - s.boxMin[2]) / s.spacing + 0.5));
  if (d.wcsph)
    for (const std::string& f : s.boundaryFaces)
      if (f == "z-" || f == "z+") n += d.boundaryLayers;
  return std::max(1L, n);
}

// The command line's own values: each one refused with the reason and its range.
void checkRunArgs(const RunArgs& a, int ranks) {
  if (a.steps && (*a.steps < 1 || *a.steps > kMaxSteps))
    throw std::runtime_error("--steps must be in [1, " + std::to_string(kMaxSteps) + "], got " + std::to_string(*a.steps));
  if (a.threads && (*a.threads < 1 || *a.threads > kMaxThreads))
    throw std::runtime_error("--threads must be >= 1 (and at most " + std::to_string(kMaxThreads) + "), got " +
                             std::to_string(*a.threads));
  if (a.minLayers && *a.minLayers < 1)
    throw std::runtime_error("--min-layers must be >= 1, got " + std::to_string(*a.minLayers));
  if (!std::isfinite(a.progressSeconds) || a.progressSeconds < 0)
    throw std::runtime_error("--progress must be a number of seconds >= 0, got " + std::to_string(a.progressSeconds));
  if (a.out.empty()) throw std::runtime_error("--out must name a folder");
  // Several ranks: the transport's own checks (built, a GPU per rank) refuse it where it cannot run.
  if (a.transport == "nccl" && ranks == 1)
    throw std::runtime_error("--transport nccl: the NCCL halo transport is not usable by a run on one rank (one slab "
                             "has no neighbour to exchange halos with); run one rank per GPU under mpirun, or use "
                             "--transport mpi");
}

// The longest file name the file system of `out` allows: NAME_MAX of the folder, or of the nearest
// folder above it where it is still to be made; 255 (Linux's usual limit) where it does not say.
long fileNameLimit(const std::string& out) {
  std::error_code ec;
  std::filesystem::path p = std::filesystem::absolute(out, ec);
  while (!ec && !std::filesystem::exists(p, ec) && p.has_parent_path() && p != p.parent_path()) p = p.parent_path();
  const long limit = ::pathconf(p.c_str(), _PC_NAME_MAX);
  return limit > 0 ? limit : 255;
}

// The scene's name must leave room in a file name for the snapshots' step, rank and temporary
// suffixes: checked before anything is written, or the run would fail at its first snapshot.
void checkSnapshotNamesFit(const Scene& scene, const std::string& origin, const std::string& out, int ranks) {
  if (scene.format == OutputFormat::None) return;
  const std::string longest = io::longestSnapshotFileName(scene.name, scene.format, ranks);
  const long limit = fileNameLimit(out);
  if (long(longest.size()) <= limit) return;
  const long room = limit - long(longest.size() - scene.name.size());
  std::ostringstream os;
  os << "scene " << origin << ": name is " << scene.name.size() << " characters: its longest " << nameOf(scene.format)
     << " snapshot file name (NAME" << longest.substr(scene.name.size()) << ", at the widest step number and PID) would be "
     << longest.size()
     << " bytes, over the " << limit << " that the file system of " << out << " allows in a file name; here a name "
     << "may have at most " << std::max(0L, room) << " characters";
  throw std::runtime_error(os.str());
}

// The scene after --set and --steps, and the output folder checked, on every rank or on none.
// `created`: rank 0 made the folder (so that a refused set-up can take it away again).
Scene loadRunScene(const RunArgs& a, const Comm& comm, bool& created) {
  Scene scene;
  collectively(comm, [&] {
    checkRunArgs(a, comm.size);
    std::vector<std::string> sets = a.sets;
    if (a.steps) sets.push_back("run.steps=" + std::to_string(*a.steps));
    scene = a.scene.empty() ? defaultScene(sets) : loadSceneFile(a.scene, sets);
    if (a.minLayers && *a.minLayers > tankLayers(scene))
      throw std::runtime_error("--min-layers " + std::to_string(*a.minLayers) + " exceeds the " +
                               std::to_string(tankLayers(scene)) + " layers of the tank's lattice along z at "
                               "physics.spacing, the largest sensible floor (a higher one makes every layer of the "
                               "grid thinner than the fluid's and loses neighbours)");
    if (!comm.root()) return;
    checkSnapshotNamesFit(scene, a.scene.empty() ? "<default dam break>" : a.scene, a.out, comm.size);
    std::error_code ec;
    created = !std::filesystem::exists(a.out, ec);
    io::ensureWritableDir(a.out);
    io::cleanStaleTemporaries(a.out);
  });
  return scene;
}

// Rank 0 removes the output folder it created for a run whose set-up was refused, when nothing
// was written into it.
struct CreatedFolder {
  std::string path;
  bool created = false;
  bool keep = false;
  ~CreatedFolder() {
    std::error_code ec;
    if (created && !keep && std::filesystem::is_empty(path, ec)) std::filesystem::remove(path, ec);
  }
};

// The state after the last step, checked for NaN and Inf whatever run.check_every is: a run never
// reports "completed", nor writes its last checkpoint, with a state that is not finite.
void checkFinalState(Simulation& sim) {
  const HostState s = sim.fetch();  // rank 0's: the global state
  collectively(sim.comm(), [&] {
    if (!sim.comm().root()) return;
    const std::string bad = describeNonFinite(s);
    if (bad.empty()) return;
    std::ostringstream os;
    os << "the final state is not finite at step " << sim.step() << " (t = " << sim.time() << " s): " << bad
       << "; try a smaller physics.dt or a larger physics.viscosity";
    throw std::runtime_error(os.str());
  });
}

SimulationOptions simulationOptions(const RunArgs& a, const Comm& comm) {
  SimulationOptions opt;
  opt.backend = a.backend;
  opt.neighbors = a.neighbors;
  opt.comm = comm;
  opt.transport = a.transport;
  opt.minLayers = a.minLayers.value_or(0);
  opt.overlap = !a.noOverlap;
  opt.balance = a.balance;
  if (a.balanceEvery) opt.balanceEvery = *a.balanceEvery;
  return opt;
}

// The scene's warnings: said on the root rank whatever --quiet says (it silences the progress lines, not
// a warning).
void printWarnings(const Scene& scene, Simulation& sim) {
  const DerivedPhysics& ph = sim.physics();
  if (ph.wcsph && scene.boundaryModel == kBoundaryMdbc)
    std::fprintf(stderr, "[ngrid] WARNING: boundary.model = \"mdbc\" (%s) is EXPERIMENTAL and not yet validated: "
                         "measured, without boundary.mdbc_no_penetration fluid passes the wall planes in a dam break, "
                         "and still water is within 6%% of "
                         "hydrostatic (README \"Physics\"); DBC is the validated wall model%s\n",
                 nameOf(scene.mdbcExtrapolation),
                 sim.backendKind() == BackendKind::Cuda
                     ? ". On CUDA it is UNVERIFIED: its kernels (2026-12-25) have not yet run their GPU tests "
                       "(tests/gpu/test_gpu_mdbc.cpp) on a card"
                     : "");
  // DualSPHysics 5.4 gives the same advice when its DensityDT 3 meets walls thinner than the support.
  if (ph.wcsph && scene.diffusionTerm == kDiffusionFourtakasFull && scene.densityDiffusion > 0 &&
      ph.boundaryLayers * scene.spacing < ph.h * (1 - 1e-9))
    std::fprintf(stderr, "[ngrid] warning: physics.density_diffusion_term = \"fourtakas_full\" with %d boundary "
                         "layers (%d dp, under the support 2h = %.3g dp): DualSPHysics advises walls that cover 2h "
                         "for this term (boundary.layers = %d)\n",
                 ph.boundaryLayers, ph.boundaryLayers, ph.h / scene.spacing,
                 int(std::ceil(ph.h / scene.spacing - 1e-9)));
  if (scene.exactKernel == ExactKernel::Flat)
    std::fprintf(stderr, "[ngrid] WARNING: gpu.exact_kernel = \"flat\" is EXPERIMENTAL: the flattened warp queues "
                         "equal the CPU bit for bit but are slower than \"queued\", the default (7.3 against "
                         "5.1 ms an interaction at 1.2M particles, H200, bench/race/README.md); the CPU "
                         "backend ignores the key\n");
}

void printStart(const Scene& scene, Simulation& sim) {
  const Comm& comm = sim.comm();
  const DerivedPhysics& ph = sim.physics();
  const std::uint32_t fluid = sim.params().nFluid;
  std::printf("[ngrid] %s: %s model, %u particles (%u fluid, %u boundary), %s neighbours on %s, grid %s\n",
              scene.name.c_str(), nameOf(scene.model), sim.particles(), fluid, sim.particles() - fluid,
              sim.neighbors().c_str(), sim.solver().device().c_str(), dimsString(sim.dims()).c_str());
  if (ph.wcsph && scene.dt <= 0)
    std::printf("[ngrid] variable dt (CFL %g, about %.3g s at rest), to t = %g s, output every %g s\n", scene.cfl,
                ph.dtEstimate, scene.endTime, scene.outputInterval);
  else
    std::printf("[ngrid] dt = %.3g s, to t = %g s, output every %g s\n", ph.dt, scene.endTime, scene.outputInterval);
  if (comm.size > 1)
    std::printf("[ngrid] %d ranks, Z slabs of %s, %s halo transport, at least %d layers (a 1-rank run with "
                "--min-layers %d gives the same state bit for bit)\n",
                comm.size, sim.decomposition().describe().c_str(), sim.ngridSolver()->transport().c_str(),
                sim.minLayers(), sim.minLayers());
}

// The run's stage times and slab counters, summed over the run.
struct RunTimes {
  StageTimes stages;
  SlabCounters counters;
  void take(Simulation& sim) {
    const StageTimes t = sim.solver().takeTimes();
    for (int s = 0; s < kStages; ++s) stages.ms[s] += t.ms[s];
    stages.steps += t.steps;
    if (NgridSolver* g = sim.ngridSolver()) {
      const SlabCounters c = g->takeCounters();
      counters.steps += c.steps;
      counters.haloA.add(c.haloA);
      counters.haloB.add(c.haloB);
      counters.zsort.add(c.zsort);
      counters.staging.add(c.staging);
    }
  }
};

struct RunEnd {
  std::string status = "completed";
  std::string error;
  double wallSeconds = 0;
  double cpuSeconds = 0;    // every rank's process CPU time over the run, summed
  int signal = 0;           // the signal that interrupted the run, agreed over the ranks
  bool inSetUp = false;     // caught before the first step
};

// summary.json, written by rank 0 (collective: the distribution block and the slowest rank's times).
void writeRunSummary(const RunArgs& a, const std::string& commandLine, Simulation& sim, RunTimes& times,
                     RunOutputs& outputs, const RunCheckpoints& checkpoints, const RunProbes& probes, const RunEnd& end,
                     bool restarted) {
  const Comm& comm = sim.comm();
  // The slowest rank's stage times: the step waits for it.
  for (int s = 0; s < kStages; ++s) times.stages.ms[s] = maxOverRanks(comm, times.stages.ms[s]);
  outputs.setOutputMs(maxOverRanks(comm, outputs.outputMs()));
  nlohmann::json j = simulationJson(sim);
  j["distribution"] = distributionJson(sim, times.counters);
  j["search"] = searchJson(sim);
  if (!comm.root()) return;
  j["status"] = end.status;
  if (!end.error.empty()) j["error"] = end.error;
  j["provenance"] = provenanceJson(commandLine);
  j["ranks"] = comm.size;
  j["threads"] = omp_get_max_threads();
  j["steps"] = sim.step();
  j["simulated_time_s"] = sim.time();
  j["wall_time_s"] = end.wallSeconds;
  j["cpu_time_s"] = end.cpuSeconds;
  j["cores_busy"] = end.wallSeconds > 0 ? end.cpuSeconds / end.wallSeconds : 0.0;
  {
    const AdvanceSeconds& h = sim.advanceSeconds();
    double relayouts = 0;
    for (const RelayoutRecord& r : sim.relayouts()) relayouts += r.fetchSeconds + r.placeSeconds + r.loadSeconds;
    j["host_seconds"] = {
        {"step", h.step},
        {"finite_check", h.finiteCheck},
        {"layout_checks", h.layoutChecks},
        {"relayouts", relayouts},
        {"rebalance", h.rebalance},
        {"outside_steps", end.wallSeconds - (h.step + h.finiteCheck + h.layoutChecks + h.rebalance)},
        {"note", "rank 0's wall clock over wall_time_s, by part: the steps (their kernels, synchronisations and "
                 "the host work between them; ms_per_step's device timers leave out the gaps between stages), the "
                 "periodic non-finite check, the grid's layout checks with the re-layouts they start (relayouts: "
                 "those re-layouts' own host time, relayouts[].host_seconds), the re-balances, and the rest "
                 "(outputs, probes, checkpoints, progress)"}};
  }
  j["cores_busy_note"] = "the CPU time of every rank's process (user and system, all threads) over the wall time";
  j["ms_per_step"] = stageTimesJson(times.stages, outputs.outputMs(), sim.wcsph());
  j["time_step"] = timeStepJson(sim);
  if (probes.enabled()) j["probes"] = {{"file", "probes.csv"}, {"samples", probes.samples()}, {"interval_s", sim.scene().probeInterval}};
  j["recall"] = outputs.recallJson();
  j["series"] = outputs.seriesJson();
  outputs.addSnapshotJson(j);
  j["checkpoint"] = checkpoints.summaryJson();
  if (end.signal != 0) {
    j["signal"] = SignalWatch::json(end.signal);
    j["signal"]["during"] = end.inSetUp ? "set-up (no step ran)" : "the run";
  }
  if (restarted) j["restarted_from"] = a.restart;
  writeJsonFile(a.out + "/summary.json", j);
}

// summary.json written, or why not ("" when written), the same on every rank: a full disk at the
// end of a run fails it with the reason, it does not abort the ranks or hide the run's own error.
std::string tryRunSummary(const RunArgs& a, const std::string& commandLine, Simulation& sim, RunTimes& times,
                          RunOutputs& outputs, const RunCheckpoints& checkpoints, const RunProbes& probes,
                          const RunEnd& end, bool restarted) {
  std::string why;
  try {
    collectively(sim.comm(), [&] {
      writeRunSummary(a, commandLine, sim, times, outputs, checkpoints, probes, end, restarted);
    });
  } catch (const std::exception& e) {
    why = std::string("summary.json not written: ") + e.what();
  }
  return why;
}

}  // namespace

int runCommand(const RunArgs& a, const Comm& comm, const std::string& commandLine) {
  CreatedFolder folder{a.out};
  const Scene scene = loadRunScene(a, comm, folder.created);
  if (a.threads) omp_set_num_threads(*a.threads);
  Simulation sim(scene, simulationOptions(a, comm));
  // The run ends after run.steps steps when that is set, else when the simulated time reaches
  // end_time (a step's worth short counts: the last step lands on it within rounding).
  const double endTime = scene.endTime;
  auto finished = [&] {
    if (scene.steps > 0) return sim.step() >= scene.steps;
    return sim.time() >= endTime - 1e-9 * sim.physics().dtEstimate;
  };

  RunOutputs outputs(scene, sim, a.out, a.syncOutput);
  RunCheckpoints checkpoints(scene, sim, outputs, a.out);
  const bool restarted = !a.restart.empty();
  if (restarted) {
    checkpoints.restart(a.restart, a.quiet);
    collectively(comm, [&] {
      if (scene.steps > 0 && sim.step() >= scene.steps)
        throw std::runtime_error("run.steps (--steps) = " + std::to_string(scene.steps) + " is at or below the step " +
                                 std::to_string(sim.step()) + " of " + a.restart + ": nothing to run (ask for more than " +
                                 std::to_string(sim.step()) + " steps)");
      if (scene.steps == 0 && sim.time() >= endTime - 1e-9 * sim.physics().dtEstimate) {
        std::ostringstream os;
        os << "run.end_time = " << endTime << " s is at or below the time " << sim.time() << " s of " << a.restart
           << ": nothing to run (raise run.end_time or pass --steps)";
        throw std::runtime_error(os.str());
      }
    });
  }
  RunProbes probes(scene, sim, a.out, restarted ? sim.time() : -1.0);
  Cadence outputCadence(scene.outputInterval);
  if (restarted) outputCadence.resumeAfter(sim.time());
  folder.keep = true;  // the set-up is accepted: what the run writes from here on stays
  if (!a.quiet && comm.root()) printStart(scene, sim);
  if (comm.root()) printWarnings(scene, sim);

  RunTimes times;
  RunEnd end;
  Progress progress(endTime, scene.steps, a.progressSeconds, !a.quiet && comm.root());
  const auto wall0 = std::chrono::steady_clock::now();
  const double cpu0 = processCpuSeconds();
  auto failed = [&](const std::exception& e) {
    end.status = "failed";
    end.error = e.what();
  };
  // SIGTERM and SIGINT are caught from main's first instruction on (installSignalHandlers) and
  // looked at here: once the set-up is complete, and after every step. A signal any rank caught
  // since the last look ends the run after a checkpoint of this step.
  const SignalWatch signals;
  auto interrupted = [&] {
    const int sig = signals.caught(comm);
    if (sig == 0) return false;
    end.status = SignalWatch::describe(sig);
    end.signal = sig;
    checkpoints.write();
    return true;
  };
  try {
    // A restarted run continues after the output of its checkpoint's step, which it already wrote.
    if (!restarted) {
      outputCadence.due(sim.time());
      outputs.output(true);
      probes.maybeSample();
    }
    // A signal during the set-up: the output and checkpoint of the state as set up (step 0, or the
    // restart's step), from which a restart starts as from the scene, and no step.
    end.inSetUp = interrupted();
    while (!end.inSetUp && !finished()) {
      sim.advance();
      probes.maybeSample();
      if (outputCadence.due(sim.time()) || (outputCadence.enabled() && finished())) {
        times.take(sim);
        outputs.output(true);
      }
      if (checkpoints.due()) checkpoints.write();
      progress.update(sim.step(), sim.time(), sim.timeSteps().last, outputs.lastRecall());
      if (interrupted()) break;
    }
    if (!outputCadence.enabled() && !end.inSetUp) outputs.output(false);
    checkFinalState(sim);
    // A completed run leaves a checkpoint of its last step too, from which it can be extended.
    if (end.status == "completed" && scene.finalCheckpoint) checkpoints.write();
    outputs.drain();
  } catch (const CollectiveError& e) {
    failed(e);
  } catch (const std::exception& e) {
    if (comm.size > 1) throw;  // not agreed by the other ranks: main aborts them all
    failed(e);
  }
  // A snapshot still in flight after a failure: waited for, its own error kept if it is the first.
  try {
    outputs.drain();
  } catch (const std::exception& e) {
    if (end.error.empty()) failed(e);
  }
  times.take(sim);
  end.wallSeconds =
      maxOverRanks(comm, std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
  end.cpuSeconds = sumOverRanks(comm, processCpuSeconds() - cpu0);
  progress.update(sim.step(), sim.time(), sim.timeSteps().last, outputs.lastRecall(), true);
  const std::string summaryError = tryRunSummary(a, commandLine, sim, times, outputs, checkpoints, probes, end, restarted);
  if (!summaryError.empty()) {
    if (end.error.empty()) end.error = summaryError;
    else if (comm.root()) std::fprintf(stderr, "[ngrid] %s\n", summaryError.c_str());
  }

  if (!end.error.empty()) {
    if (comm.size > 1) throw CollectiveError(end.error);
    throw std::runtime_error(end.error);
  }
  // An interruption is said whatever --quiet says: a batch log must show why the run ended.
  if (end.signal != 0 && comm.root())
    std::fprintf(stderr, "ngrid: interrupted by %s %s, at step %ld (t = %g s): %s%s/summary.json written\n",
                 SignalWatch::origin(end.signal).c_str(), end.inSetUp ? "during set-up" : "during the run", sim.step(),
                 sim.time(), checkpoints.enabled() ? "checkpoint and " : "", a.out.c_str());
  if (!a.quiet && comm.root()) {
    const StageTimes& t = times.stages;
    std::printf("[ngrid] %s after %ld steps in %.1f s (%.3f ms/step); summary in %s/summary.json\n", end.status.c_str(),
                sim.step(), end.wallSeconds,
                t.steps ? (t.ms[kMaintain] + t.ms[kSearch] + t.ms[kDensity] + t.ms[kForces]) / t.steps : 0.0,
                a.out.c_str());
  }
  return end.status == "completed" ? 0 : 3;
}

}  // namespace ngrid
