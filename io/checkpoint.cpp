#include "checkpoint.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "atomic_file.hpp"
#include "checkpoint_attributes.hpp"
#include "hash_mix.hpp"
#include "hdf5_util.hpp"
#include "io/build_info.hpp"
#include "mpi/collective.hpp"

namespace ngrid::io {
namespace {

std::string dimsText(const GridDims& d) {
  return std::to_string(d.nx) + " x " + std::to_string(d.ny) + " x " + std::to_string(d.nz);
}

// The sum over cells of a hash of (global index, bits of the cell): independent of how the cells
// are split over ranks, so a checkpoint written on P ranks verifies when read on any other count.
std::uint64_t partialChecksum(const HostState& s, std::uint64_t offset) {
  std::uint64_t sum = 0;
  const long long n = static_cast<long long>(s.size());
#pragma omp parallel for reduction(+ : sum) schedule(static)
  for (long long c = 0; c < n; ++c) {
    std::uint32_t w[17] = {};
    std::memcpy(w, &s.posp[c], 16);
    std::memcpy(w + 4, &s.veld[c], 16);
    w[8] = s.id[c];
    if (s.withPrev) std::memcpy(w + 9, &s.prev[c], 16);
    if (!s.listRef.empty()) std::memcpy(w + 13, &s.listRef[c], 16);
    std::uint64_t h = mix(offset + std::uint64_t(c));
    for (std::uint32_t v : w) h = mix(h ^ v);
    sum += h;
  }
  return sum;
}

std::uint64_t checksumOverRanks(const Comm& comm, std::uint64_t v) {
  std::uint64_t total = v;
  if (comm.size > 1) MPI_Allreduce(&v, &total, 1, MPI_UINT64_T, MPI_SUM, comm.comm);
  return total;
}

struct Block {
  std::uint64_t offset, count;
};

std::vector<Block> allBlocks(const Comm& comm, Block mine) {
  std::vector<Block> all(comm.size);
  if (comm.size == 1) {
    all[0] = mine;
  } else {
    std::uint64_t m[2] = {mine.offset, mine.count};
    std::vector<std::uint64_t> v(2 * comm.size);
    MPI_Allgather(m, 2, MPI_UINT64_T, v.data(), 2, MPI_UINT64_T, comm.comm);
    for (int r = 0; r < comm.size; ++r) all[r] = {v[2 * r], v[2 * r + 1]};
  }
  return all;
}

// "" when the blocks cover [0, total) exactly; otherwise what is wrong.
std::string tilingProblem(std::vector<Block> blocks, std::uint64_t total) {
  std::vector<int> rank(blocks.size());
  for (std::size_t r = 0; r < rank.size(); ++r) rank[r] = int(r);
  std::stable_sort(rank.begin(), rank.end(), [&](int a, int b) { return blocks[a].offset < blocks[b].offset; });
  std::uint64_t next = 0;
  for (int r : rank) {
    if (blocks[r].count == 0) continue;
    if (blocks[r].offset != next)
      return "rank " + std::to_string(r) + "'s cells start at " + std::to_string(blocks[r].offset) + ", expected " +
             std::to_string(next) + (blocks[r].offset > next ? " (a gap)" : " (an overlap)");
    next += blocks[r].count;
  }
  if (next != total) return "the blocks cover " + std::to_string(next) + " cells of " + std::to_string(total);
  return "";
}

// The message tail that points at the previous checkpoint when there is one.
std::string previousHint(const std::string& path) {
  const std::string prev = previousCheckpointPath(path);
  std::error_code ec;
  return std::filesystem::exists(prev, ec) ? " (the previous checkpoint is " + prev + ")" : "";
}

// Puts `tmp` in place as `path`, the checkpoint it replaces kept as `prev`. The order keeps two
// distinct checkpoints under the two names at every moment, whatever kills the process: (1) a hard
// link PREV.tmpPID to the current checkpoint, (2) `tmp` renamed over `path`, (3) the link renamed
// over `prev`. A kill after (1) or (2) leaves the link as a stale temporary file, which the next
// run's cleanStaleTemporaries() finishes (after (2)) or drops (after (1): it is `path` itself), so
// `prev` never holds the same checkpoint as `path`.
void rotateInto(const std::string& tmp, const std::string& path) {
  const std::string prev = previousCheckpointPath(path);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    syncAndRename(tmp, path);
    return;
  }
  const std::string link = temporaryPath(prev);
  std::remove(link.c_str());
  if (::link(path.c_str(), link.c_str()) != 0) {
    // No hard links on this file system: the current checkpoint moves to prev first (a short gap
    // without `path`, never two names for one checkpoint).
    if (std::rename(path.c_str(), prev.c_str()) != 0)
      throw std::runtime_error("cannot rename " + path + " to " + prev + ": " + std::strerror(errno));
    syncAndRename(tmp, path);
    return;
  }
  try {
    syncAndRename(tmp, path);
  } catch (...) {
    std::remove(link.c_str());
    throw;
  }
  if (std::rename(link.c_str(), prev.c_str()) != 0) {
    const int err = errno;
    std::remove(link.c_str());
    throw std::runtime_error("the checkpoint is in place as " + path + ", but the one before could not be kept as " +
                             prev + ": " + std::strerror(err));
  }
}

// An open checkpoint with its scalars read and checked; datasets opened.
struct OpenCheckpoint {
  h5::Hid file, posp, veld, id, prev, listRef;  // listRef: when the file holds the pair list's reference
  CheckpointData meta;
  std::uint64_t checksum = 0;
};

void openChecked(const std::string& path, const Comm& comm, const CheckpointExpect& expect, OpenCheckpoint& o) {
  const std::string ctx = "checkpoint " + path;
  collectively(comm, [&] {
    if (!comm.root()) return;
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw std::runtime_error(ctx + ": no such file" + previousHint(path));
    if (std::filesystem::is_directory(path, ec)) throw std::runtime_error(ctx + ": is a folder");
  });
  collectively(comm, [&] {
    // Independent metadata reads: a damaged header read on one rank fails there, not inside a
    // broadcast that the other ranks wait in.
    h5::Hid fapl = h5::mpioFileAccess(comm, false);
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl);
    if (f < 0)
      throw std::runtime_error(ctx + ": cannot open as HDF5 (truncated, damaged or not HDF5): " + h5::errorStack() +
                               previousHint(path));
    o.file = h5::Hid(f);
  });
  collectively(comm, [&] {
    const htri_t marked = H5Aexists(o.file, "ngrid_checkpoint");
    if (marked == 0) throw std::runtime_error(ctx + ": not an ngrid checkpoint (no attribute ngrid_checkpoint)");
    CheckpointAttributes a;
    std::uint64_t stored = 0;
    try {
      if (marked < 0) h5::check(-1, "attribute ngrid_checkpoint", "H5Aexists");
      readIdentity(o.file, a);
      if (a.format != kCheckpointFormat)
        throw std::runtime_error("checkpoint format " + std::to_string(a.format) + " (written by ngrid " + a.version +
                                 "), this ngrid reads format " + std::to_string(kCheckpointFormat) +
                                 (a.format < 6 ? " (its ids carry no particle kind)" : ""));
      if (!expect.anyVersion && a.version != buildInfo().version)
        throw std::runtime_error("written by ngrid " + a.version + ", this is ngrid " + buildInfo().version +
                                 ": a restart would not reproduce the run bit for bit");
      stored = readOtherAttributes(o.file, a);
    } catch (const std::exception& e) {
      const std::string m = e.what();
      if (m.compare(0, 10, "attribute ") == 0)
        throw std::runtime_error(ctx + ": a damaged or missing attribute: " + m + previousHint(path));
      throw std::runtime_error(ctx + ": " + m);
    }
    if (attributesHash(a) != stored)
      throw std::runtime_error(ctx + ": attributes checksum mismatch, its attributes are damaged or were edited" +
                               previousHint(path));
    const std::string bad = implausible(a);
    if (!bad.empty()) throw std::runtime_error(ctx + ": " + bad + previousHint(path));
    CheckpointData& m = o.meta;
    static_cast<RunPoint&>(m) = a.point;
    m.version = a.version;
    m.scene = a.scene;
    m.integrator = a.integrator;
    m.cells = a.cells;
    m.state.dims = {int(a.dims[0]), int(a.dims[1]), int(a.dims[2])};
    m.state.nReal = std::uint32_t(a.particles);
    m.state.nBound = std::uint32_t(a.boundary);
    m.state.withPrev = a.verletMemory != 0;
    o.checksum = a.checksum;
    if (expect.particles != 0 && a.particles != expect.particles)
      throw std::runtime_error(ctx + ": holds " + std::to_string(a.particles) + " particles, expected " +
                               std::to_string(expect.particles));
    if (expect.boundary >= 0 && a.boundary != std::uint64_t(expect.boundary))
      throw std::runtime_error(ctx + ": holds " + std::to_string(a.boundary) + " boundary particles, the scene has " +
                               std::to_string(expect.boundary));
    if (expect.verletMemory >= 0 && a.verletMemory != expect.verletMemory)
      throw std::runtime_error(ctx + (a.verletMemory ? ": holds a WCSPH state (Verlet memory), the scene runs mueller"
                                                     : ": holds a Mueller state (no Verlet memory), the scene runs wcsph"));
    if (!expect.integrator.empty() && a.integrator != expect.integrator)
      throw std::runtime_error(ctx + ": holds a state of the " + a.integrator + " integrator, the scene runs " +
                               expect.integrator + " (physics.integrator): a restart continues the integrator "
                               "that wrote the checkpoint");
    struct {
      const char* name;
      h5::Hid* id;
      std::vector<std::uint64_t> dims;
    } sets[] = {{"posp", &o.posp, {m.cells, 4}},
                {"veld", &o.veld, {m.cells, 4}},
                {"id", &o.id, {m.cells}},
                {"prev", &o.prev, {m.cells, 4}}};
    for (auto& s : sets) {
      if (s.id == &o.prev && !m.state.withPrev) continue;
      if (H5Lexists(o.file, s.name, H5P_DEFAULT) <= 0)
        throw std::runtime_error(ctx + ": dataset " + s.name + " is missing");
      *s.id = h5::Hid(h5::check(H5Dopen2(o.file, s.name, H5P_DEFAULT), ctx, std::string("dataset ") + s.name));
      if (h5::datasetDims(*s.id) != s.dims)
        throw std::runtime_error(ctx + ": dataset " + s.name + " is not " + std::to_string(m.cells) + " x " +
                                 std::to_string(s.dims.size() == 2 ? 4 : 1));
    }
    // Optional: the exact grid's pair list, each cell's position at its build (HostState::listRef).
    if (H5Lexists(o.file, "list_reference", H5P_DEFAULT) > 0) {
      o.listRef = h5::Hid(h5::check(H5Dopen2(o.file, "list_reference", H5P_DEFAULT), ctx, "dataset list_reference"));
      if (h5::datasetDims(o.listRef) != std::vector<std::uint64_t>{m.cells, 4})
        throw std::runtime_error(ctx + ": dataset list_reference is not " + std::to_string(m.cells) + " x 4");
    }
  });
}

}  // namespace

void writeCheckpoint(const std::string& path, const Comm& comm, const CheckpointData& data) {
  const std::string ctx = "checkpoint " + path;
  const HostState& s = data.state;
  h5::Quiet quiet;

  // Rank 0's scalars, checked against every rank's.
  const RunPoint at = fromRoot(comm, static_cast<const RunPoint&>(data));
  const std::string scene = fromRoot(comm, data.scene);
  const std::string integrator = fromRoot(comm, data.integrator);
  long dimsNReal[6] = {s.dims.nx, s.dims.ny, s.dims.nz, long(s.nReal), long(s.nBound), s.withPrev ? 1L : 0L};
  long root[6];
  std::copy(dimsNReal, dimsNReal + 6, root);
  if (comm.size > 1) MPI_Bcast(root, 6, MPI_LONG, 0, comm.comm);
  // The pair list's reference travels when rank 0's block holds one (every rank with cells then must).
  int withRef = comm.root() && !s.listRef.empty() ? 1 : 0;
  if (comm.size > 1) MPI_Bcast(&withRef, 1, MPI_INT, 0, comm.comm);
  const std::vector<Block> blocks = allBlocks(comm, {data.cellOffset, std::uint64_t(s.size())});
  std::uint64_t cells = 0;
  for (const Block& b : blocks) cells += b.count;
  collectively(comm, [&] {
    if (s.veld.size() != s.size() || s.id.size() != s.size() || s.prev.size() != (s.withPrev ? s.size() : 0))
      throw std::runtime_error(ctx + ": state arrays of different lengths (posp " + std::to_string(s.size()) +
                               ", veld " + std::to_string(s.veld.size()) + ", id " + std::to_string(s.id.size()) +
                               ", prev " + std::to_string(s.prev.size()) + ")");
    if (s.listRef.size() != (withRef && s.size() ? s.size() : 0))
      throw std::runtime_error(ctx + ": the pair list's reference holds " + std::to_string(s.listRef.size()) +
                               " cells, the block " + std::to_string(s.size()) + " (rank 0's has " +
                               (withRef ? "one" : "none") + ")");
    if (!std::equal(root, root + 6, dimsNReal))
      throw std::runtime_error(ctx + ": grid " + dimsText(s.dims) + " with " + std::to_string(s.nReal) +
                               " particles differs from rank 0's " + std::to_string(root[0]) + " x " +
                               std::to_string(root[1]) + " x " + std::to_string(root[2]) + " with " +
                               std::to_string(root[3]));
  });
  collectively(comm, [&] {
    if (!comm.root()) return;
    const std::string gap = tilingProblem(blocks, cells);
    if (!gap.empty()) throw std::runtime_error(ctx + ": the ranks' blocks do not tile the grid: " + gap);
    if (s.dims.cells() != 0 && s.dims.cells() != cells)
      throw std::runtime_error(ctx + ": grid " + dimsText(s.dims) + " has " + std::to_string(s.dims.cells()) +
                               " cells, the ranks pass " + std::to_string(cells));
    if (s.nReal > cells)
      throw std::runtime_error(ctx + ": " + std::to_string(s.nReal) + " particles in " + std::to_string(cells) + " cells");
  });
  const std::uint64_t checksum = checksumOverRanks(comm, partialChecksum(s, data.cellOffset));
  collectively(comm, [&] {
    // A folder under the previous checkpoint's name would only fail the rotation at the end.
    std::error_code ec;
    if (comm.root() && std::filesystem::is_directory(previousCheckpointPath(path), ec))
      throw std::runtime_error(ctx + ": " + previousCheckpointPath(path) + " is a folder: the previous checkpoint could "
                               "not be kept there");
  });

  CheckpointAttributes a;
  a.version = buildInfo().version;
  a.scene = scene;
  a.dims = {root[0], root[1], root[2]};
  a.cells = cells;
  a.particles = std::uint64_t(root[3]);
  a.boundary = std::uint64_t(root[4]);
  a.checksum = checksum;
  a.verletMemory = root[5];
  a.integrator = integrator;
  a.point = at;
  const int sets = (root[5] ? 4 : 3) + withRef;
  const std::uint64_t bytes = cells * ((root[5] ? 52 : 36) + (withRef ? 16 : 0));
  h5::CollectiveFile f(comm, path, ctx,
                       h5::CollectiveFile::estimate(bytes, sets, scene.size() + a.layout.size() + 1024));
  f.step([&] { writeAttributes(f.file(), a); });
  const hid_t posp = f.dataset("posp", H5T_IEEE_F32LE, cells, 4);
  const hid_t veld = f.dataset("veld", H5T_IEEE_F32LE, cells, 4);
  const hid_t id = f.dataset("id", H5T_STD_U32LE, cells, 0);
  const hid_t prev = root[5] ? f.dataset("prev", H5T_IEEE_F32LE, cells, 4) : H5I_INVALID_HID;
  const hid_t ref = withRef ? f.dataset("list_reference", H5T_IEEE_F32LE, cells, 4) : H5I_INVALID_HID;
  f.flush();
  f.writeRows(posp, H5T_NATIVE_FLOAT, data.cellOffset, s.size(), s.posp.data());
  f.writeRows(veld, H5T_NATIVE_FLOAT, data.cellOffset, s.size(), s.veld.data());
  f.writeRows(id, H5T_NATIVE_UINT32, data.cellOffset, s.size(), s.id.data());
  if (root[5]) f.writeRows(prev, H5T_NATIVE_FLOAT, data.cellOffset, s.size(), s.prev.data());
  if (withRef) f.writeRows(ref, H5T_NATIVE_FLOAT, data.cellOffset, s.size(), s.listRef.data());
  f.commit([&](const std::string& tmp) { rotateInto(tmp, path); });
}

CheckpointData readCheckpointInfo(const std::string& path, const Comm& comm, const CheckpointExpect& expect) {
  h5::Quiet quiet;
  OpenCheckpoint o;
  openChecked(path, comm, expect, o);
  return std::move(o.meta);
}

CheckpointData readCheckpoint(const std::string& path, const Comm& comm, std::uint64_t cellOffset,
                              std::uint64_t cellCount, const CheckpointExpect& expect) {
  const std::string ctx = "checkpoint " + path;
  h5::Quiet quiet;
  OpenCheckpoint o;
  openChecked(path, comm, expect, o);
  CheckpointData& m = o.meta;
  collectively(comm, [&] {
    if (cellOffset > m.cells || (cellCount != kRestOfGrid && cellCount > m.cells - cellOffset))
      throw std::runtime_error(ctx + ": cells [" + std::to_string(cellOffset) + ", " +
                               (cellCount == kRestOfGrid ? "end" : std::to_string(cellOffset + cellCount)) +
                               ") requested, the file holds " + std::to_string(m.cells));
    if (cellCount == kRestOfGrid) cellCount = m.cells - cellOffset;
    m.state.resize(cellCount);
    m.cellOffset = cellOffset;
  });
  // One agreed step per collective read, so that a read failing on one rank leaves no other in the next.
  h5::Hid dxpl;
  collectively(comm, [&] { dxpl = h5::collectiveTransfer(); });
  auto read = [&](const h5::Hid& dset, hid_t memType, void* into) {
    collectively(comm, [&] {
      try {
        h5::readRows(dset, memType, cellOffset, cellCount, into, dxpl);
      } catch (const std::exception& e) {
        throw std::runtime_error(ctx + ": " + e.what() + previousHint(path));
      }
    });
  };
  read(o.posp, H5T_NATIVE_FLOAT, m.state.posp.data());
  read(o.veld, H5T_NATIVE_FLOAT, m.state.veld.data());
  read(o.id, H5T_NATIVE_UINT32, m.state.id.data());
  if (m.state.withPrev) read(o.prev, H5T_NATIVE_FLOAT, m.state.prev.data());
  if (o.listRef.get() != H5I_INVALID_HID) {
    m.state.listRef.resize(cellCount);
    read(o.listRef, H5T_NATIVE_FLOAT, m.state.listRef.data());
  }
  const std::uint64_t mine = partialChecksum(m.state, cellOffset);
  const bool tiled = tilingProblem(allBlocks(comm, {cellOffset, cellCount}), m.cells).empty();
  const std::uint64_t total = tiled ? checksumOverRanks(comm, mine) : mine;
  collectively(comm, [&] {
    if ((tiled || cellCount == m.cells) && total != o.checksum)
      throw std::runtime_error(ctx + ": checksum mismatch, the cells are damaged" + previousHint(path));
  });
  return std::move(o.meta);
}

}  // namespace ngrid::io
