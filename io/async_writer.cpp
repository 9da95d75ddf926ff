#include "async_writer.hpp"

#include <chrono>
#include <cstdio>
#include <exception>
#include <string>

#include "mpi/collective.hpp"

namespace ngrid::io {
namespace {
double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

bool backgroundWritesAvailable() {
  int initialized = 0, level = MPI_THREAD_SINGLE;
  MPI_Initialized(&initialized);
  if (!initialized) return false;
  MPI_Query_thread(&level);
  return level >= MPI_THREAD_MULTIPLE;
}

AsyncSnapshotWriter::AsyncSnapshotWriter(const Comm& comm,
                                         const std::function<std::unique_ptr<SnapshotWriter>(const Comm&)>& makeInner) {
  if (!backgroundWritesAvailable())
    throw std::logic_error("background snapshot writes need MPI initialised with MPI_THREAD_MULTIPLE");
  comm_ = comm;
  MPI_Comm_dup(comm.comm, &comm_.comm);
  try {
    inner_ = makeInner(comm_);
    // One thread for the writer's life, started here (the caller agrees on construction across
    // ranks), so that handing a snapshot over later cannot fail on one rank alone.
    thread_ = std::thread([this] { work(); });
  } catch (...) {
    inner_.reset();
    MPI_Comm_free(&comm_.comm);
    throw;
  }
}

AsyncSnapshotWriter::~AsyncSnapshotWriter() {
  try {
    drain();
  } catch (const std::exception& e) {
    // Reached only when the run is already ending on another error.
    std::fprintf(stderr, "[ngrid] %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "[ngrid] a background snapshot write failed\n");
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
  inner_.reset();
  // Collective in principle: skipped while an exception unwinds one rank towards MPI_Abort.
  if (std::uncaught_exceptions() == 0) MPI_Comm_free(&comm_.comm);
}

void AsyncSnapshotWriter::work() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [this] { return stop_ || busy_; });
    if (!busy_) return;  // stopped with nothing to write
    lock.unlock();
    const auto t0 = std::chrono::steady_clock::now();
    std::exception_ptr failure;
    try {
      collectively(comm_, [&] { inner_->write(pending_, info_); });
    } catch (const CollectiveError& e) {
      failure = std::make_exception_ptr(CollectiveError(context() + e.what()));
    } catch (const std::exception& e) {
      failure = std::make_exception_ptr(std::runtime_error(context() + e.what()));
    } catch (...) {
      failure = std::make_exception_ptr(std::runtime_error(context() + "unknown error"));
    }
    pending_ = HostState{};
    const double ms = msSince(t0);
    lock.lock();
    writeMs_ += ms;
    error_ = failure;
    busy_ = false;
    done_.notify_all();
  }
}

std::string AsyncSnapshotWriter::context() const {
  return "snapshot of step " + std::to_string(info_.step) + " (written in the background): ";
}

void AsyncSnapshotWriter::drain() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (busy_) {
    const auto t0 = std::chrono::steady_clock::now();
    done_.wait(lock, [this] { return !busy_; });
    waitMs_ += msSince(t0);
  }
  if (error_) {
    std::exception_ptr e = error_;
    error_ = nullptr;
    std::rethrow_exception(e);
  }
}

void AsyncSnapshotWriter::handOver(HostState&& state, const SnapshotInfo& info, std::string why) {
  SnapshotInfo in;
  if (why.empty()) {
    try {
      in = info;
    } catch (const std::exception& e) {
      why = std::string("copying the snapshot's metadata: ") + e.what();
    }
  }
  // Every rank hands its part over, or none does: the writer threads meet in collective writes.
  // (The thread is idle here, so this thread may use the duplicate communicator.)
  const bool failed = !why.empty();
  if (comm_.size > 1 && anyRank(comm_, failed))
    throw CollectiveError("snapshot of step " + std::to_string(info.step) +
                          " not handed to the background writer on every rank" + (failed ? ": " + why : std::string()));
  if (failed) throw std::runtime_error("snapshot of step " + std::to_string(info.step) + ": " + why);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pending_ = std::move(state);
    info_ = std::move(in);
    busy_ = true;
  }
  wake_.notify_all();
}

void AsyncSnapshotWriter::write(const HostState& local, const SnapshotInfo& info) {
  drain();
  HostState s;
  std::string why;
  try {
    s = local;
  } catch (const std::exception& e) {
    why = std::string("copying the state: ") + e.what();
  }
  handOver(std::move(s), info, why);
}

void AsyncSnapshotWriter::write(HostState&& local, const SnapshotInfo& info) {
  drain();
  handOver(std::move(local), info, "");
}

void AsyncSnapshotWriter::continueSeries(long step) {
  drain();
  inner_->continueSeries(step);
}

std::vector<std::string> AsyncSnapshotWriter::files() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return busy_ ? std::vector<std::string>{} : inner_->files();
}

double AsyncSnapshotWriter::writeMs() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return writeMs_;
}

double AsyncSnapshotWriter::waitMs() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return waitMs_;
}

}  // namespace ngrid::io
