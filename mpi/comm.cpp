#include "comm.hpp"

#include <stdexcept>

namespace ngrid {

MpiSession::MpiSession(int* argc, char*** argv) {
  int provided = 0;
  // MPI_THREAD_MULTIPLE for the background snapshot writer (io/async_writer.hpp); with less the
  // snapshots are written synchronously.
  if (MPI_Init_thread(argc, argv, MPI_THREAD_MULTIPLE, &provided) != MPI_SUCCESS)
    throw std::runtime_error("MPI_Init_thread failed");
}

MpiSession::~MpiSession() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (!finalized) MPI_Finalize();
}

Comm Comm::world() {
  Comm c;
  MPI_Comm_rank(MPI_COMM_WORLD, &c.rank);
  MPI_Comm_size(MPI_COMM_WORLD, &c.size);
  return c;
}

namespace {
void nodeComm(MPI_Comm comm, int& rank, int& size) {
  MPI_Comm local;
  MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &local);
  MPI_Comm_rank(local, &rank);
  MPI_Comm_size(local, &size);
  MPI_Comm_free(&local);
}
}  // namespace

int Comm::localRank() const {
  int r, s;
  nodeComm(comm, r, s);
  return r;
}

int Comm::localSize() const {
  int r, s;
  nodeComm(comm, r, s);
  return s;
}

}  // namespace ngrid
