// Checkpoints: the whole simulation state in one HDF5 file, written collectively through MPI-IO,
// from which a run continues bit for bit (CPU backend).
//
// The file holds every cell of the grid in grid order (cell index i + nx (j + ny k)), fillers
// included, and what Simulation::restore needs beside it. It is written under a temporary name and
// renamed into place when complete; the checkpoint it replaces is kept as previousCheckpointPath()
// until the next one is complete, so the last two complete checkpoints always exist and a crash at
// any moment leaves a complete latest checkpoint (or none, before the first).
#pragma once
#include <cstdint>
#include <limits>
#include <string>

#include "mpi/comm.hpp"
#include "kernels/host_state.hpp"
#include "run_point.hpp"

namespace ngrid::io {

// Where the run stood (the RunPoint: step, time, Verlet step, re-layout schedule) and its state.
struct CheckpointData : RunPoint {
  // This rank's block of cells, contiguous in grid order: posp, veld and id (and prev, the Verlet
  // memory, when state.withPrev), fillers included; state.nBound the boundary particles' count.
  // state.dims is the global grid (all zero for a state that is not a grid, e.g. the comparator's
  // particle set); state.nReal the number of real particles in the whole grid.
  HostState state;
  std::uint64_t cellOffset = 0;  // global cell index of state's first cell (0 on one rank)
  std::string scene;             // scene TOML text
  std::string integrator;        // the time integration whose state this is ("verlet", "symplectic", ...)
  std::string version;           // read: the ngrid version that wrote the file (write: ignored)
  std::uint64_t cells = 0;       // read: cells in the whole file (write: ignored, the sum of blocks)
};

// What readCheckpoint insists on besides a complete, undamaged file of this format.
struct CheckpointExpect {
  std::uint32_t particles = 0;   // > 0: the file must hold exactly this many real particles
  std::int64_t boundary = -1;    // >= 0: ... and this many boundary particles of them
  int verletMemory = -1;         // 0 or 1: the file must (not) hold the Verlet memory (a Mueller or WCSPH state)
  std::string integrator;        // not empty: the file must hold a state of this integrator (physics.integrator)
  bool anyVersion = false;       // false: the file must come from this ngrid version (bit-for-bit restart)
};

// Reads from cellOffset to the end of the grid.
constexpr std::uint64_t kRestOfGrid = std::numeric_limits<std::uint64_t>::max();

// Collective over `comm`. Every rank passes its own block (data.state, data.cellOffset); the blocks
// must tile the grid exactly: together [0, cells) with no gap or overlap, and cells ==
// state.dims.cells() when dims are set. A rank may pass an empty block. The scalars (the RunPoint
// and the scene) are taken from rank 0; dims and nReal must agree on
// every rank (the global grid's, not a slab's: a slab's dims are refused).
// On failure every rank throws the same error and the previous checkpoints are untouched.
void writeCheckpoint(const std::string& path, const Comm& comm, const CheckpointData& data);

// Collective over `comm`. Each rank reads cells [cellOffset, cellOffset + cellCount) of the grid
// (kRestOfGrid: to the end; blocks may overlap, so on one rank readCheckpoint(path, comm) reads
// everything). The result's state.dims and state.nReal are the global grid's, as written, so on
// one rank it goes straight into Simulation::restore. The checksum of the cells is verified when
// the ranks' blocks tile the grid or a rank reads all of it. Throws, naming the file and the
// reason, when it is missing, truncated, not a checkpoint, of another format or ngrid version,
// corrupt (checksum), or does not hold the requested cells or the expected particle count.
CheckpointData readCheckpoint(const std::string& path, const Comm& comm, std::uint64_t cellOffset = 0,
                              std::uint64_t cellCount = kRestOfGrid, const CheckpointExpect& expect = {});

// Collective. Everything but the cells (state.dims, state.nReal, step, time, ... set; the state's
// arrays empty), with the same checks as readCheckpoint: for a caller that needs the grid's
// dims to work out its block before reading it.
CheckpointData readCheckpointInfo(const std::string& path, const Comm& comm, const CheckpointExpect& expect = {});

// Where writeCheckpoint keeps the checkpoint that `path` replaced: "run/ckpt.h5" -> "run/ckpt.prev.h5".
inline std::string previousCheckpointPath(const std::string& path) {
  const std::size_t slash = path.rfind('/'), dot = path.rfind('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash) || dot == slash + 1)
    return path + ".prev";
  return path.substr(0, dot) + ".prev" + path.substr(dot);
}

// The checkpoint file format version this ngrid writes and reads.
// 2: the WCSPH state (boundary particle count, the Verlet memory "prev", the Verlet step).
// 3: attributes_checksum, a hash over every other attribute (checked on reading, with the values'
//    plausibility: step >= 0, time finite and >= 0, grid dims positive and matching the cells).
// 4: integrator (the time integration's name: a state of one is refused by a run of another) and
//    symplectic_dt (the symplectic scheme's next step, RunPoint::symplecticDt).
// 5: list_reference, optional (the exact grid's pair list: each cell's position at the list's build,
//    HostState::listRef), covered by the cells' checksum.
// 6: id holds the particle code (kernels/particle_code.hpp: the kind, fluid or boundary, beside the
//    id; format 5's plain ids told boundary particles by their range and are refused).
constexpr int kCheckpointFormat = 6;

}  // namespace ngrid::io
