// Errors and small collectives over the ranks of one simulation.
//
// A CollectiveError is thrown by every rank together with the same message: the run can then end
// cleanly (summary written, MPI finalised). Any other exception on one rank of several is fatal:
// main prints it and calls MPI_Abort, so that the other ranks do not hang in a collective.
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "comm.hpp"

namespace ngrid {

struct CollectiveError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Runs f() on every rank. If it throws on any rank, every rank throws a CollectiveError with the
// message of the lowest failing rank. On one rank no MPI call is made.
template <class F>
void collectively(const Comm& comm, F&& f);

// Whether any rank passes true. One rank: the value itself, no MPI call.
bool anyRank(const Comm& comm, bool mine);
// Root's value on every rank.
std::string broadcastString(const Comm& comm, const std::string& s, int root = 0);
template <class T>
void broadcastValue(const Comm& comm, T& v, int root = 0) {
  if (comm.size > 1) MPI_Bcast(&v, int(sizeof(T)), MPI_BYTE, root, comm.comm);
}
double maxOverRanks(const Comm& comm, double v);
double sumOverRanks(const Comm& comm, double v);
long long minOverRanks(const Comm& comm, long long v);
// Every rank's value, on every rank.
std::vector<long long> allGather(const Comm& comm, long long v);

namespace detail {
// Exchanges the failure flags; throws the CollectiveError if any rank failed.
void settleCollective(const Comm& comm, bool failed, const std::string& message);
}  // namespace detail

template <class F>
void collectively(const Comm& comm, F&& f) {
  bool failed = false;
  std::string message;
  try {
    f();
  } catch (const std::exception& e) {
    if (comm.size == 1) throw;
    failed = true;
    message = e.what();
  }
  detail::settleCollective(comm, failed, message);
}

}  // namespace ngrid
