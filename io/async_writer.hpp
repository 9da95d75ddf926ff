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
#include <condition_variable>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "snapshot_writer.hpp"

namespace ngrid::io {

// Whether MPI runs with MPI_THREAD_MULTIPLE (asked for by MpiSession).
bool backgroundWritesAvailable();

class AsyncSnapshotWriter final : public SnapshotWriter {
 public:
  // `makeInner` builds the real writer on the communicator it is given (a duplicate of `comm`).
  // Collective over `comm`; starts the writer thread.
  AsyncSnapshotWriter(const Comm& comm, const std::function<std::unique_ptr<SnapshotWriter>(const Comm&)>& makeInner);
  ~AsyncSnapshotWriter() override;

  // Collective: waits for the snapshot before, then hands this one to the writer thread (on every
  // rank, or on none, with the same error everywhere).
  void write(const HostState& local, const SnapshotInfo& info) override;
  void write(HostState&& local, const SnapshotInfo& info) override;
  void continueSeries(long step) override;
  // The files of the snapshots written so far; call after drain() (empty while one is in flight).
  std::vector<std::string> files() const override;
  // Waits for the snapshot in flight; rethrows its error ("snapshot of step N (written in the
  // background): ...", a CollectiveError on several ranks).
  void drain() override;

  // Milliseconds the writer thread spent writing, and the run spent waiting for it, so far.
  double writeMs() const;
  double waitMs() const;

 private:
  void work();
  // Copies `info` and hands both over, on every rank or (with `why` set on any rank) on none.
  void handOver(HostState&& state, const SnapshotInfo& info, std::string why);
  std::string context() const;

  Comm comm_;  // the duplicate, used by the writer thread (and by this one while it is idle)
  std::unique_ptr<SnapshotWriter> inner_;
  std::thread thread_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, done_;
  bool busy_ = false, stop_ = false;  // a snapshot is handed over and not yet written; the thread ends
  std::exception_ptr error_;
  HostState pending_;
  SnapshotInfo info_;
  double writeMs_ = 0, waitMs_ = 0;
};

}  // namespace ngrid::io
