// The outputs of a run at the output cadence: the state gathered, its recall measured (and the grid
// re-laid when it is low), the diagnostics series on rank 0, and a snapshot handed to the writer
// (in the background unless --sync-output). Collective on several ranks.
#pragma once
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "io/async_writer.hpp"
#include "io/snapshot_writer.hpp"
#include "simulation.hpp"
#include "summary.hpp"

namespace ngrid {

class RunOutputs {
 public:
  // Collective: builds the snapshot writer of scene.format in folder `out` ("none": no writer).
  RunOutputs(const Scene& scene, Simulation& sim, const std::string& out, bool syncOutput);

  // Gathers the state, measures recall (re-laying a grid that has fallen under the threshold),
  // records a series point on rank 0 and, if `snapshot`, writes a snapshot. Collective.
  void output(bool snapshot);
  // A restart continues the snapshot series of its checkpoint's step (collective).
  void continueSeries(long step);
  // Waits for a snapshot in flight and rethrows its error.
  void drain();
  bool hasWriter() const { return bool(writer_); }

  double lastRecall() const { return lastRecall_; }
  double outputMs() const { return outputMs_; }
  void setOutputMs(double ms) { outputMs_ = ms; }
  // summary.json parts (rank 0): recall, series, snapshots and how they were written.
  nlohmann::json recallJson() const;
  nlohmann::json seriesJson() const;
  void addSnapshotJson(nlohmann::json& summary) const;

 private:
  const Scene& scene_;
  Simulation& sim_;
  bool syncOutput_;
  std::unique_ptr<io::SnapshotWriter> writer_;
  io::AsyncSnapshotWriter* background_ = nullptr;
  std::vector<SeriesPoint> series_;
  double outputMs_ = 0, recallMin_ = 1.0, recallSum_ = 0, lastRecall_ = -1;
  int recallCount_ = 0;
  long long excluded_ = 0;  // fluid particles excluded at the last output (physics.density_out_min/_max)
  long long escapedMost_ = 0;  // the most fluid particles past a wall plane at any output so far (warned at each new most)
};

}  // namespace ngrid
