// HDF5 plumbing shared by the snapshot writer and the checkpoints (internal to io/; only .cpp files
// built with parallel HDF5 include it).
#pragma once
#include <hdf5.h>

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "mpi/comm.hpp"

namespace ngrid::io::h5 {

// An owned HDF5 identifier, closed with the function that matches its kind.
class Hid {
 public:
  Hid() = default;
  explicit Hid(hid_t id) : id_(id) {}
  ~Hid() { reset(); }
  Hid(Hid&& o) noexcept : id_(o.id_) { o.id_ = H5I_INVALID_HID; }
  Hid& operator=(Hid&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  hid_t get() const { return id_; }
  operator hid_t() const { return id_; }
  herr_t close();  // closes now and returns the result (H5Fclose's result matters: it flushes)
  void reset() { close(); }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

// Turns HDF5's automatic error printing off while alive (our exceptions carry the reason instead).
class Quiet {
 public:
  Quiet();
  ~Quiet();
  Quiet(const Quiet&) = delete;
  Quiet& operator=(const Quiet&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

// The HDF5 error stack as one line ("unable to open file: truncated file: eof = ..."), then cleared.
std::string errorStack();

// Throws "`context`: `what`: <HDF5's reason>" if `r` < 0; returns `r`.
hid_t check(hid_t r, const std::string& context, const std::string& what);

// File access through MPI-IO on `comm`, collective metadata, HDF5 1.8 file format (readable by
// every HDF5 since 1.8, ParaView's included; large attributes allowed).
Hid mpioFileAccess(const Comm& comm);
Hid collectiveTransfer();

// Attributes on an object (all collective in parallel HDF5: every rank passes the same value).
void writeAttr(hid_t obj, const char* name, double v);
void writeAttr(hid_t obj, const char* name, std::int64_t v);
void writeAttr(hid_t obj, const char* name, std::uint64_t v);
void writeAttr(hid_t obj, const char* name, std::uint32_t v);
void writeAttr(hid_t obj, const char* name, const std::vector<std::int32_t>& v);
void writeAttr(hid_t obj, const char* name, const std::string& v);
bool hasAttr(hid_t obj, const char* name);
// Readers: throw "attribute NAME: ..." when it is missing or of another kind.
double readAttrDouble(hid_t obj, const char* name);
std::int64_t readAttrInt(hid_t obj, const char* name);
std::uint64_t readAttrUInt(hid_t obj, const char* name);
std::vector<std::int64_t> readAttrInts(hid_t obj, const char* name);
std::string readAttrString(hid_t obj, const char* name);

// A contiguous dataset of rows x cols (cols == 0: one-dimensional), never filled before writing.
Hid createDataset(hid_t file, const char* name, hid_t fileType, std::uint64_t rows, int cols);
// Rows [row0, row0 + n) of a dataset, written or read collectively (`n` may be 0 on some ranks).
void writeRows(hid_t dset, hid_t memType, std::uint64_t row0, std::uint64_t n, const void* data, hid_t dxpl);
void readRows(hid_t dset, hid_t memType, std::uint64_t row0, std::uint64_t n, void* data, hid_t dxpl);
// The dataset's dimensions.
std::vector<std::uint64_t> datasetDims(hid_t dset);

// Rank 0 removes a temporary file when the scope ends, unless `keep` was set after the file was
// renamed into place (snapshots and checkpoints alike).
struct RemoveUnlessKept {
  bool root;
  std::string path;
  bool keep = false;
  ~RemoveUnlessKept() {
    if (root && !keep) std::remove(path.c_str());
  }
};

}  // namespace ngrid::io::h5
