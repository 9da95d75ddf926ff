#include "async_writer.hpp"

#include <chrono>
#include <cstdio>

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
  } catch (...) {
    MPI_Comm_free(&comm_.comm);
    throw;
  }
}

AsyncSnapshotWriter::~AsyncSnapshotWriter() {
  try {
    drain();
  } catch (const std::exception& e) {
    // Reached only when the run is already ending on another error.
    std::fprintf(stderr, "[ngrid] snapshot write failed: %s\n", e.what());
  }
  inner_.reset();
  MPI_Comm_free(&comm_.comm);
}

void AsyncSnapshotWriter::drain() {
  if (thread_.joinable()) {
    const auto t0 = std::chrono::steady_clock::now();
    thread_.join();
    waitMs_ += msSince(t0);
  }
  if (error_) {
    std::exception_ptr e = error_;
    error_ = nullptr;
    std::rethrow_exception(e);
  }
}

void AsyncSnapshotWriter::start() {
  thread_ = std::thread([this] {
    const auto t0 = std::chrono::steady_clock::now();
    try {
      collectively(comm_, [&] { inner_->write(pending_, info_); });
    } catch (...) {
      error_ = std::current_exception();
    }
    pending_ = HostState{};
    writeMs_ += msSince(t0);
  });
}

void AsyncSnapshotWriter::write(const HostState& local, const SnapshotInfo& info) {
  drain();
  pending_ = local;
  info_ = info;
  start();
}

void AsyncSnapshotWriter::write(HostState&& local, const SnapshotInfo& info) {
  drain();
  pending_ = std::move(local);
  info_ = info;
  start();
}

void AsyncSnapshotWriter::continueSeries(long step) {
  drain();
  inner_->continueSeries(step);
}

std::vector<std::string> AsyncSnapshotWriter::files() const {
  const_cast<AsyncSnapshotWriter*>(this)->drain();
  return inner_->files();
}

}  // namespace ngrid::io
