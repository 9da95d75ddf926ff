// Error agreement for collective I/O: every rank learns whether any rank failed, and all of them
// throw the same error together, so that no rank is left waiting in a collective call.
#pragma once
#include <cstdint>
#include <string>

#include "mpi/comm.hpp"

namespace ngrid::io {

// Collective. Each rank passes the reason its part failed, or "" if it succeeded. If any rank
// failed, every rank throws std::runtime_error with the message of the lowest failing rank (with
// " (rank R)" appended on more than one rank).
void agree(const Comm& comm, const std::string& localError);

// Collective. Runs `f` on every rank, catching its exception, then agree()s.
template <class F>
void collectiveStep(const Comm& comm, F&& f) {
  std::string err;
  try {
    f();
  } catch (const std::exception& e) {
    err = e.what();
    if (err.empty()) err = "unknown error";
  }
  agree(comm, err);
}

// Collective. Rank 0's value on every rank.
std::string fromRoot(const Comm& comm, const std::string& s);
long fromRoot(const Comm& comm, long v);
double fromRoot(const Comm& comm, double v);

// Collective. The sum over ranks of `n` before this rank (MPI_Exscan; 0 on rank 0), and in total.
struct RankOffset {
  std::uint64_t offset = 0, total = 0;
};
RankOffset exclusiveOffset(const Comm& comm, std::uint64_t n);

// Collective. ensureWritableDir on rank 0, then every rank checks that it sees the folder and can
// write there (a node-local path on a cluster fails here, naming the rank).
void ensureWritableDirOnAllRanks(const Comm& comm, const std::string& dir);

}  // namespace ngrid::io
