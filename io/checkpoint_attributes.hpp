// The attributes of a checkpoint file (format 3), described once (internal to io/; built with
// parallel HDF5 only).
//
// One table in checkpoint_attributes.cpp names every attribute, says where its value lives in
// CheckpointAttributes and which values a run can use. Writing, reading, the attributes checksum and
// the plausibility checks all walk that table; a new attribute is one member here and one row there
// (and a new format version: the checksum covers every row, in the table's order).
#pragma once
#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

#include "checkpoint.hpp"
#include "run_point.hpp"

namespace ngrid::io {

// The words of the `layout` attribute: how the datasets are to be read.
extern const char* const kCheckpointLayout;

// The attributes' values as the file stores them.
struct CheckpointAttributes {
  std::int64_t format = kCheckpointFormat;  // ngrid_checkpoint
  std::string version;                      // ngrid_version: the ngrid that wrote the file
  std::string layout = kCheckpointLayout;
  std::string scene;                        // the scene's TOML text
  std::vector<std::int64_t> dims;           // grid_dims (int32 in the file): 0 0 0 for a particle set
  std::uint64_t cells = 0;                  // rows of every dataset
  std::uint64_t particles = 0;              // real particles (ids below this)
  std::uint64_t boundary = 0;               // boundary_particles, of the real ones
  std::uint64_t checksum = 0;               // over the cells (io/checkpoint.cpp)
  std::int64_t verletMemory = 0;            // 1: the dataset prev is stored
  std::string integrator;                   // the time integration that wrote the state
  RunPoint point;                           // verlet_step, symplectic_dt, step, next_relayout_try, relayout_backoff, time
};

// The hash of every attribute in table order (stored as attributes_checksum).
std::uint64_t attributesHash(const CheckpointAttributes& a);

// Writes every attribute, then attributes_checksum (HDF5 attribute writes: collective on a parallel
// file, every rank passing the same values).
void writeAttributes(hid_t file, const CheckpointAttributes& a);

// Reads ngrid_checkpoint and ngrid_version, which say what file this is: checked before the others
// are read, so that another format is named as such and not as a file missing an attribute.
void readIdentity(hid_t file, CheckpointAttributes& a);

// Reads every other attribute; returns attributes_checksum as stored. A missing or unreadable
// attribute throws "attribute NAME: ...".
std::uint64_t readOtherAttributes(hid_t file, CheckpointAttributes& a);

// "" when a run can use the values; otherwise the first row's objection, naming the value.
std::string implausible(const CheckpointAttributes& a);

}  // namespace ngrid::io
