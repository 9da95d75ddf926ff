// Snapshots written in the background: the run hands a snapshot over and steps on while a thread of
// the writer's own writes it, so that the file system's time hides behind the next steps.
//
// One snapshot is in flight at a time: the next write, drain() and every other call first wait for
// the one before. The inner writer is made on a duplicate of the run's communicator, used by the
// writer thread only, so its collective writes never meet the run's own messages; this needs MPI
// initialised with MPI_THREAD_MULTIPLE (backgroundWritesAvailable()). A failed write surfaces at
// the next call into the writer, on every rank alike (CollectiveError on several ranks), and like
// any failed snapshot leaves no file under its final name. Calls into HDF5 elsewhere in the
// program (checkpoints) must drain() first: the HDF5 library is used by one thread at a time.
#pragma once
#include <exception>
#include <functional>
#include <memory>
#include <thread>

#include "snapshot_writer.hpp"

namespace ngrid::io {

// Whether MPI runs with MPI_THREAD_MULTIPLE (asked for by MpiSession).
bool backgroundWritesAvailable();

class AsyncSnapshotWriter final : public SnapshotWriter {
 public:
  // `makeInner` builds the real writer on the communicator it is given (a duplicate of `comm`).
  // Collective over `comm`.
  AsyncSnapshotWriter(const Comm& comm, const std::function<std::unique_ptr<SnapshotWriter>(const Comm&)>& makeInner);
  ~AsyncSnapshotWriter() override;

  void write(const HostState& local, const SnapshotInfo& info) override;
  void write(HostState&& local, const SnapshotInfo& info) override;
  void continueSeries(long step) override;
  std::vector<std::string> files() const override;
  // Waits for the snapshot in flight; rethrows its error.
  void drain() override;

  // Milliseconds the writer thread spent writing, and the run spent waiting for it, so far.
  double writeMs() const { return writeMs_; }
  double waitMs() const { return waitMs_; }

 private:
  void start();

  Comm comm_;  // the duplicate; freed last
  std::unique_ptr<SnapshotWriter> inner_;
  std::thread thread_;
  std::exception_ptr error_;
  HostState pending_;
  SnapshotInfo info_;
  double writeMs_ = 0, waitMs_ = 0;
};

}  // namespace ngrid::io
