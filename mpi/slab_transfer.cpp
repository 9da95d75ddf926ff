#include "slab_transfer.hpp"

#include <climits>
#include <stdexcept>

namespace ngrid {
namespace {

// A Vec4 as one MPI element, so that counts stay in cells.
class Vec4Type {
 public:
  Vec4Type() {
    MPI_Type_contiguous(4, MPI_FLOAT, &t_);
    MPI_Type_commit(&t_);
  }
  ~Vec4Type() { MPI_Type_free(&t_); }
  Vec4Type(const Vec4Type&) = delete;
  Vec4Type& operator=(const Vec4Type&) = delete;
  MPI_Datatype get() const { return t_; }

 private:
  MPI_Datatype t_;
};

int cellCount(std::size_t n) {
  if (n > std::size_t(INT_MAX))
    throw std::runtime_error("slab transfer: a slab of " + std::to_string(n) + " cells exceeds MPI's int count");
  return int(n);
}

void countsAndOffsets(const SlabDecomposition& d, std::vector<int>& counts, std::vector<int>& offsets) {
  counts.resize(std::size_t(d.ranks()));
  offsets.resize(std::size_t(d.ranks()));
  for (int r = 0; r < d.ranks(); ++r) {
    counts[r] = cellCount(d.layerCells() * std::size_t(d.owned(r)));
    offsets[r] = cellCount(d.firstOwnedCell(r));
  }
}

}  // namespace

HostState scatterSlabs(const Comm& comm, const SlabDecomposition& d, const HostState& g) {
  HostState out;
  out.dims = d.ownedDims(comm.rank);
  std::uint32_t counts3[3] = {g.nReal, g.nBound, g.withPrev ? 1u : 0u};
  if (comm.size > 1) MPI_Bcast(counts3, 3, MPI_UINT32_T, 0, comm.comm);
  out.nReal = counts3[0];
  out.nBound = counts3[1];
  out.withPrev = counts3[2] != 0;
  out.resize(out.dims.cells());
  if (comm.size == 1) {
    if (g.size() != out.size()) throw std::logic_error("scatterSlabs: the state does not fill the grid");
    out.posp = g.posp;
    out.veld = g.veld;
    out.id = g.id;
    out.prev = g.prev;
    out.listRef = g.listRef;
    return out;
  }
  if (comm.root() && g.size() != d.global().cells()) throw std::logic_error("scatterSlabs: the state does not fill the grid");
  std::vector<int> counts, offsets;
  countsAndOffsets(d, counts, offsets);
  const Vec4Type v4;
  const int n = cellCount(out.size());
  MPI_Scatterv(comm.root() ? g.posp.data() : nullptr, counts.data(), offsets.data(), v4.get(), out.posp.data(), n,
               v4.get(), 0, comm.comm);
  MPI_Scatterv(comm.root() ? g.veld.data() : nullptr, counts.data(), offsets.data(), v4.get(), out.veld.data(), n,
               v4.get(), 0, comm.comm);
  MPI_Scatterv(comm.root() ? g.id.data() : nullptr, counts.data(), offsets.data(), MPI_UINT32_T, out.id.data(), n,
               MPI_UINT32_T, 0, comm.comm);
  if (out.withPrev)
    MPI_Scatterv(comm.root() ? g.prev.data() : nullptr, counts.data(), offsets.data(), v4.get(), out.prev.data(), n,
                 v4.get(), 0, comm.comm);
  // Rank 0 says whether the list's reference travels (1), or does not fill the grid (-1: every rank
  // throws, none waits in a scatter that rank 0 left).
  int withRef = comm.root() && !g.listRef.empty() ? (g.listRef.size() == g.size() ? 1 : -1) : 0;
  MPI_Bcast(&withRef, 1, MPI_INT, 0, comm.comm);
  if (withRef < 0) throw std::logic_error("scatterSlabs: the list's reference does not fill the grid");
  if (withRef) {
    out.listRef.resize(out.size());
    MPI_Scatterv(comm.root() ? g.listRef.data() : nullptr, counts.data(), offsets.data(), v4.get(), out.listRef.data(),
                 n, v4.get(), 0, comm.comm);
  }
  return out;
}

HostState gatherSlabs(const Comm& comm, const SlabDecomposition& d, const HostState& owned) {
  if (owned.size() != d.ownedDims(comm.rank).cells()) throw std::logic_error("gatherSlabs: wrong slab size");
  if (comm.size == 1) {
    HostState g = owned;
    g.dims = d.global();
    return g;
  }
  HostState g;
  g.shapeLike(owned);
  g.dims = GridDims{};
  if (comm.root()) {
    g.dims = d.global();
    g.resize(g.dims.cells());
  }
  std::vector<int> counts, offsets;
  countsAndOffsets(d, counts, offsets);
  const Vec4Type v4;
  const int n = cellCount(owned.size());
  MPI_Gatherv(owned.posp.data(), n, v4.get(), g.posp.data(), counts.data(), offsets.data(), v4.get(), 0, comm.comm);
  MPI_Gatherv(owned.veld.data(), n, v4.get(), g.veld.data(), counts.data(), offsets.data(), v4.get(), 0, comm.comm);
  MPI_Gatherv(owned.id.data(), n, MPI_UINT32_T, g.id.data(), counts.data(), offsets.data(), MPI_UINT32_T, 0, comm.comm);
  if (owned.withPrev)
    MPI_Gatherv(owned.prev.data(), n, v4.get(), g.prev.data(), counts.data(), offsets.data(), v4.get(), 0, comm.comm);
  // The list's reference travels from every rank or from none (the list is built on all of them at
  // once); agreed first, so that a rank out of step throws on every rank instead of leaving a gather.
  const int mine = owned.listRef.empty() ? 0 : (owned.listRef.size() == owned.size() ? 1 : 2);
  int low = mine, high = mine;
  MPI_Allreduce(&mine, &low, 1, MPI_INT, MPI_MIN, comm.comm);
  MPI_Allreduce(&mine, &high, 1, MPI_INT, MPI_MAX, comm.comm);
  if (low != high || high == 2)
    throw std::logic_error("gatherSlabs: the pair list's reference is not every slab's (or is not the slab's size)");
  if (high == 1) {
    if (comm.root()) g.listRef.resize(g.size());
    MPI_Gatherv(owned.listRef.data(), n, v4.get(), g.listRef.data(), counts.data(), offsets.data(), v4.get(), 0,
                comm.comm);
  }
  return g;
}

std::vector<Vec4> gatherSamples(const Comm& comm, const std::vector<Vec4>& mine) {
  if (comm.size == 1) return mine;
  const int n = cellCount(mine.size());
  std::vector<int> counts(std::size_t(comm.size)), offsets(std::size_t(comm.size));
  MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm.comm);
  std::vector<Vec4> out;
  if (comm.root()) {
    long long total = 0;
    for (int r = 0; r < comm.size; ++r) {
      offsets[r] = int(total);
      total += counts[r];
    }
    out.resize(std::size_t(total));
  }
  const Vec4Type v4;
  MPI_Gatherv(mine.data(), n, v4.get(), out.data(), counts.data(), offsets.data(), v4.get(), 0, comm.comm);
  return out;
}

std::size_t strideOffset(std::size_t first, std::size_t stride) {
  const std::size_t r = first % stride;
  return r == 0 ? 0 : stride - r;
}

}  // namespace ngrid
