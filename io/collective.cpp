#include "collective.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "atomic_file.hpp"

namespace ngrid::io {

void agree(const Comm& comm, const std::string& localError) {
  if (comm.size <= 1) {
    if (!localError.empty()) throw std::runtime_error(localError);
    return;
  }
  int mine = localError.empty() ? comm.size : comm.rank, first = comm.size;
  MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, comm.comm);
  if (first == comm.size) return;
  std::string msg = localError;
  unsigned long long len = msg.size();
  MPI_Bcast(&len, 1, MPI_UNSIGNED_LONG_LONG, first, comm.comm);
  msg.resize(len);
  MPI_Bcast(msg.data(), int(len), MPI_CHAR, first, comm.comm);
  throw std::runtime_error(msg + " (rank " + std::to_string(first) + ")");
}

std::string fromRoot(const Comm& comm, const std::string& s) {
  if (comm.size <= 1) return s;
  std::string out = comm.root() ? s : std::string();
  unsigned long long len = out.size();
  MPI_Bcast(&len, 1, MPI_UNSIGNED_LONG_LONG, 0, comm.comm);
  out.resize(len);
  // Large scene texts are fine: MPI counts are int, and a scene is far below 2 GiB.
  if (len) MPI_Bcast(out.data(), int(len), MPI_CHAR, 0, comm.comm);
  return out;
}

long fromRoot(const Comm& comm, long v) {
  if (comm.size > 1) MPI_Bcast(&v, 1, MPI_LONG, 0, comm.comm);
  return v;
}

double fromRoot(const Comm& comm, double v) {
  if (comm.size > 1) MPI_Bcast(&v, 1, MPI_DOUBLE, 0, comm.comm);
  return v;
}

RankOffset exclusiveOffset(const Comm& comm, std::uint64_t n) {
  RankOffset r;
  if (comm.size <= 1) return {0, n};
  std::uint64_t off = 0, total = 0;
  MPI_Exscan(&n, &off, 1, MPI_UINT64_T, MPI_SUM, comm.comm);
  if (comm.rank == 0) off = 0;  // MPI_Exscan leaves rank 0's result undefined
  MPI_Allreduce(&n, &total, 1, MPI_UINT64_T, MPI_SUM, comm.comm);
  return {off, total};
}

void ensureWritableDirOnAllRanks(const Comm& comm, const std::string& dir) {
  collectiveStep(comm, [&] {
    if (comm.root()) ensureWritableDir(dir);
  });
  collectiveStep(comm, [&] {
    if (comm.root()) return;
    if (!std::filesystem::is_directory(dir))
      throw std::runtime_error("output folder " + dir + ": not visible here (not on a shared file system?)");
    if (::access(dir.c_str(), W_OK) != 0)
      throw std::runtime_error("output folder not writable: " + dir + ": " + std::strerror(errno));
  });
}

}  // namespace ngrid::io
