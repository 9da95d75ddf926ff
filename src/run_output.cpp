#include "run_output.hpp"

#include <chrono>
#include <cstdio>

#include "diagnostics.hpp"
#include "mpi/collective.hpp"

namespace ngrid {

RunOutputs::RunOutputs(const Scene& scene, Simulation& sim, const std::string& out, bool syncOutput)
    : scene_(scene), sim_(sim), syncOutput_(syncOutput) {
  const Comm& comm = sim.comm();
  collectively(comm, [&] {
    auto make = [&](const Comm& c) -> std::unique_ptr<io::SnapshotWriter> {
      if (scene.format == OutputFormat::Vtk) return io::makeVtkWriter(out, scene.name, c);
      return io::makeHdf5Writer(out, scene.name, c);
    };
    if (scene.format == OutputFormat::None) return;
    // Snapshots are written in the background while the run steps on (io/async_writer.hpp), unless
    // --sync-output asks otherwise or MPI lacks MPI_THREAD_MULTIPLE.
    if (!syncOutput && io::backgroundWritesAvailable()) {
      auto w = std::make_unique<io::AsyncSnapshotWriter>(comm, make);
      background_ = w.get();
      writer_ = std::move(w);
    } else {
      writer_ = make(comm);
    }
  });
}

void RunOutputs::output(bool snapshot) {
  const Comm& comm = sim_.comm();
  const auto t0 = std::chrono::steady_clock::now();
  // The whole state comes to rank 0 only for a recall sample or a one-rank snapshot (on several
  // ranks each writes its own slab); the diagnostics never need it (Simulation::diagnostics).
  const bool wantState = (snapshot && writer_ && comm.size == 1) || sim_.searchTraits().measuresRecall;
  HostState s = wantState ? sim_.fetch() : HostState{};
  // An exact search finds every neighbour by construction: its recall is 1, not sampled.
  double recall = sim_.searchTraits().exact ? 1.0 : -1.0;
  if (sim_.searchTraits().measuresRecall) {
    recall = sim_.recallOf(s).recall;
    if (recall < scene_.recallThreshold && sim_.relayout("recall", recall)) {
      s = sim_.fetch();
      recall = sim_.relayouts().back().recallAfter;
    }
    recallMin_ = std::min(recallMin_, recall);
    recallSum_ += recall;
    ++recallCount_;
    lastRecall_ = recall;
  }
  // Summed where the state lives at every output, snapshot or not, so that a series adds in one order.
  const Diagnostics diag = sim_.diagnostics();
  if (comm.root()) {
    series_.push_back({sim_.step(), sim_.time(), diag, recall});
    const long long excluded = series_.back().diag.excluded;
    if (excluded > excluded_) {
      const SphParams& p = sim_.params();
      std::fprintf(stderr,
                   "[ngrid] warning: %lld fluid particles excluded by t = %.4f s (%lld since the last output): their "
                   "density left [%g, %g] kg/m^3 (physics.density_out_min / _max); they no longer take part\n",
                   excluded, sim_.time(), excluded - excluded_, double(p.rhoOutMin), double(p.rhoOutMax));
      excluded_ = excluded;
    }
    const Diagnostics& d = series_.back().diag;
    if (d.escaped > escapedMost_) {
      std::string where;
      for (int w = 0; w < kEscapedWalls; ++w)
        if (d.escapedBy[std::size_t(w)] > 0)
          where += (where.empty() ? "" : ", ") + std::string(escapedWallName(w)) + " " + std::to_string(d.escapedBy[std::size_t(w)]);
      std::fprintf(stderr,
                   "[ngrid] warning: %lld fluid particles past the wall planes at t = %.4f s (%s; the deepest %.3g m "
                   "past), the most so far (summary.json: escaped_by_wall)\n",
                   d.escaped, sim_.time(), where.c_str(), d.escapeDepth);
      escapedMost_ = d.escaped;
    }
  }
  if (snapshot && writer_) {
    const io::SnapshotInfo info{sim_.step(), sim_.time(), scene_.sourceText};
    // Each rank hands its own slab to the (collective) writer.
    if (comm.size > 1) writer_->write(sim_.fetchLocal(), info);
    else writer_->write(std::move(s), info);
  }
  outputMs_ += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void RunOutputs::continueSeries(long step) {
  if (writer_) writer_->continueSeries(step);
}

void RunOutputs::drain() {
  if (writer_) writer_->drain();
}

nlohmann::json RunOutputs::recallJson() const {
  if (sim_.searchTraits().exact)
    return {{"min", 1.0}, {"mean", 1.0}, {"measurements", 0}, {"exact", true},
            {"note", std::string("the ") + sim_.neighbors() + " search visits every pair within the support: not sampled"}};
  return {{"min", recallCount_ ? recallMin_ : 1.0},
          {"mean", recallCount_ ? recallSum_ / recallCount_ : 1.0},
          {"measurements", recallCount_},
          {"samples_per_measurement", scene_.recallSamples},
          {"exact", false}};
}

nlohmann::json RunOutputs::seriesJson() const { return ngrid::seriesJson(series_); }

void RunOutputs::addSnapshotJson(nlohmann::json& j) const {
  if (!writer_) return;
  j["snapshots"] = writer_->files();
  j["snapshot_writes"] =
      background_ ? nlohmann::json{{"mode", "background"},
                                   {"write_ms", background_->writeMs()},
                                   {"waited_ms", background_->waitMs()},
                                   {"note", "write_ms: the writer thread's time on snapshots (rank 0), hidden "
                                            "behind the steps except waited_ms, the run's time waiting for it"}}
                  : nlohmann::json{{"mode", "synchronous"},
                                   {"reason", syncOutput_ ? "--sync-output" : "MPI without MPI_THREAD_MULTIPLE"}};
}

}  // namespace ngrid
