// The MPI context: initialised once in main, passed to what needs it. ngrid is an MPI program from
// the start; without mpirun it runs as one rank.
#pragma once
#include <mpi.h>

#include <string>

namespace ngrid {

class MpiSession {
 public:
  MpiSession(int* argc, char*** argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
};

struct Comm {
  MPI_Comm comm = MPI_COMM_WORLD;
  int rank = 0, size = 1;
  static Comm world();
  // A communicator of this process alone (the default of a Simulation): no MPI call is made on it,
  // so that programs that never initialise MPI can use it.
  static Comm self() { return Comm{MPI_COMM_SELF, 0, 1}; }
  bool root() const { return rank == 0; }
  // Rank within the node (for choosing a GPU).
  int localRank() const;
  int localSize() const;
};

}  // namespace ngrid
