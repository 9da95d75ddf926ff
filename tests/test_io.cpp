// The I/O layer: VTK XML pieces and .pvd, parallel HDF5 snapshots with XDMF, checkpoints. Every
// test is collective and sizes its data from the communicator, so the same tests run on 1 rank
// and under mpiexec on several; files are read back on rank 0 independently of the writers.
#include <gtest/gtest.h>
#include <mpi.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "io/async_writer.hpp"
#include "io/atomic_file.hpp"
#include "io/checkpoint.hpp"
#include "io/output_dir.hpp"
#include "mpi/collective.hpp"
#include "test_kinds.hpp"
#include "test_state.hpp"
#include "io/snapshot_writer.hpp"
#include "io/build_info.hpp"
#include "src/simulation.hpp"

#if NGRID_HAVE_HDF5
#include <hdf5.h>
#endif

using namespace ngrid;
namespace fs = std::filesystem;

namespace {

Comm world() { return Comm::world(); }

// A fresh folder, the same on every rank (rank 0 names, empties and creates it).
std::string sharedDir(const std::string& name) {
  const Comm c = world();
  std::string d = (fs::temp_directory_path() /
                   ("ngrid_io_" + name + "_" + std::to_string(::getpid()) + "_p" + std::to_string(c.size)))
                      .string();
  d = fromRoot(c, d);
  if (c.root()) {
    fs::remove_all(d);
    fs::create_directories(d);
  }
  MPI_Barrier(c.comm);
  return d;
}

void removeShared(const std::string& d) {
  MPI_Barrier(MPI_COMM_WORLD);
  if (world().root()) fs::remove_all(d);
}

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in.good()) << path;
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

std::vector<std::string> leftovers(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp") != std::string::npos) out.push_back(e.path().string());
  return out;
}

// Runs f on every rank and expects each to throw an error that contains `what`.
template <class F>
void expectThrowWith(F&& f, const std::string& what) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one containing \"" << what << "\"";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

// A global grid of 7 x 3 x (3P + 2) cells with values that test bit-exactness (-0, a denormal,
// a NaN with a payload), fillers (+inf, ids >= nReal) spread through it, and real ids shuffled.
// Rank r owns layers [3r, 3r + 3), the last rank 5 layers: blocks of different sizes.
struct TestGrid {
  HostState all;
  std::vector<std::uint64_t> offset, count;  // per rank, in cells

  explicit TestGrid(int ranks, unsigned seed = 1) {
    all.dims = {7, 3, 3 * ranks + 2};
    const std::size_t n = all.dims.cells();
    all.resize(n);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1.0f, 2.0f);
    std::normal_distribution<float> g(0.0f, 1.0f);
    std::vector<bool> filler(n);
    std::uint32_t real = 0;
    for (std::size_t c = 0; c < n; ++c) real += !(filler[c] = (c % 5 == 3));
    all.nReal = real;
    std::vector<std::uint32_t> ids(real);
    for (std::uint32_t i = 0; i < real; ++i) ids[i] = i;
    std::shuffle(ids.begin(), ids.end(), rng);
    std::uint32_t nextReal = 0, nextFiller = real;
    const float inf = std::numeric_limits<float>::infinity();
    for (std::size_t c = 0; c < n; ++c) {
      if (filler[c]) {
        all.posp[c] = {inf, inf, inf, 0};
        all.veld[c] = {0, 0, 0, 0};
        all.id[c] = nextFiller++;
      } else {
        all.posp[c] = {u(rng), u(rng), u(rng), 1000.0f * g(rng)};
        all.veld[c] = {g(rng), g(rng), g(rng), 1000.0f + g(rng)};
        all.id[c] = ids[nextReal++];
      }
    }
    all.posp[0].x = -0.0f;
    all.veld[1].y = 1e-40f;
    const std::uint32_t nanBits = 0x7fc12345u;
    std::memcpy(&all.posp[2].w, &nanBits, 4);
    const std::size_t layer = std::size_t(all.dims.nx) * all.dims.ny;
    for (int r = 0; r < ranks; ++r) {
      offset.push_back(layer * 3 * r);
      count.push_back(layer * (r == ranks - 1 ? 5 : 3));
    }
  }

  // Rank r's block: global dims and nReal, its cells only.
  HostState block(int r) const {
    HostState s;
    s.dims = all.dims;
    s.nReal = all.nReal;
    s.posp.assign(all.posp.begin() + offset[r], all.posp.begin() + offset[r] + count[r]);
    s.veld.assign(all.veld.begin() + offset[r], all.veld.begin() + offset[r] + count[r]);
    s.id.assign(all.id.begin() + offset[r], all.id.begin() + offset[r] + count[r]);
    return s;
  }
};

// The real particles of `s` in order, as the snapshot writers store them.
struct Expected {
  std::vector<float> pos, vel, rho, pr;
  std::vector<std::uint32_t> id;
  explicit Expected(const HostState& s) {
    for (std::size_t c = 0; c < s.size(); ++c) {
      if (!isActive(s.id[c], s.nReal)) continue;
      for (float v : {s.posp[c].x, s.posp[c].y, s.posp[c].z}) pos.push_back(v);
      for (float v : {s.veld[c].x, s.veld[c].y, s.veld[c].z}) vel.push_back(v);
      rho.push_back(s.veld[c].w);
      pr.push_back(s.posp[c].w);
      id.push_back(s.id[c]);
    }
  }
};

template <class T>
bool sameBits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// ---- VTK XML reading (our own files: appended raw, UInt64 headers) ----

// The attribute `name` of the first tag at or after `from` that starts with `tag`.
std::string xmlAttr(const std::string& text, const std::string& tag, const std::string& name, std::size_t from = 0) {
  const std::size_t p = text.find(tag, from);
  if (p == std::string::npos) return "";
  const std::size_t e = text.find('>', p);
  const std::string t = text.substr(p, e - p);
  const std::size_t a = t.find(" " + name + "=\"");
  if (a == std::string::npos) return "";
  const std::size_t b = a + name.size() + 3;
  return t.substr(b, t.find('"', b) - b);
}

struct VtpFile {
  std::string header;
  long points = -1;
  std::map<std::string, std::vector<char>> arrays;  // raw bytes by name
  std::map<std::string, std::string> types;
  std::map<std::string, int> comps;
};

VtpFile readVtp(const std::string& path) {
  VtpFile v;
  const std::string text = readText(path);
  const std::string marker = "<AppendedData encoding=\"raw\">";
  const std::size_t m = text.find(marker);
  EXPECT_NE(m, std::string::npos) << path;
  if (m == std::string::npos) return v;
  const std::size_t base = text.find('_', m + marker.size()) + 1;
  v.header = text.substr(0, m);
  EXPECT_NE(v.header.find("<VTKFile type=\"PolyData\""), std::string::npos);
  EXPECT_NE(v.header.find("header_type=\"UInt64\""), std::string::npos);
  EXPECT_NE(v.header.find("byte_order=\"LittleEndian\""), std::string::npos);
  v.points = std::stol(xmlAttr(v.header, "<Piece", "NumberOfPoints"));
  EXPECT_EQ(std::stol(xmlAttr(v.header, "<Piece", "NumberOfVerts")), v.points);
  for (std::size_t p = v.header.find("<DataArray"); p != std::string::npos; p = v.header.find("<DataArray", p + 1)) {
    if (xmlAttr(v.header, "<DataArray", "format", p) != "appended") continue;
    const std::string name = xmlAttr(v.header, "<DataArray", "Name", p);
    const std::size_t off = base + std::stoull(xmlAttr(v.header, "<DataArray", "offset", p));
    std::uint64_t bytes = 0;
    EXPECT_LE(off + 8, text.size());
    std::memcpy(&bytes, text.data() + off, 8);
    EXPECT_LE(off + 8 + bytes, text.size()) << name;
    v.arrays[name].assign(text.data() + off + 8, text.data() + off + 8 + bytes);
    v.types[name] = xmlAttr(v.header, "<DataArray", "type", p);
    v.comps[name] = std::stoi(xmlAttr(v.header, "<DataArray", "NumberOfComponents", p));
  }
  EXPECT_NE(text.find("</AppendedData>\n</VTKFile>"), std::string::npos) << path << " is not complete";
  return v;
}

template <class T>
std::vector<T> as(const std::vector<char>& bytes) {
  std::vector<T> v(bytes.size() / sizeof(T));
  if (!v.empty()) std::memcpy(v.data(), bytes.data(), v.size() * sizeof(T));
  return v;
}

void expectVtpHolds(const std::string& path, const HostState& s) {
  const VtpFile v = readVtp(path);
  const Expected e(s);
  const std::size_t n = e.id.size();
  EXPECT_EQ(v.points, long(n)) << path;
  EXPECT_TRUE(sameBits(as<float>(v.arrays.at("position")), e.pos)) << path;
  EXPECT_TRUE(sameBits(as<float>(v.arrays.at("velocity")), e.vel)) << path;
  EXPECT_TRUE(sameBits(as<float>(v.arrays.at("density")), e.rho)) << path;
  EXPECT_TRUE(sameBits(as<float>(v.arrays.at("pressure")), e.pr)) << path;
  EXPECT_TRUE(sameBits(as<std::uint32_t>(v.arrays.at("id")), e.id)) << path;
  EXPECT_EQ(v.types.at("position"), "Float32");
  EXPECT_EQ(v.comps.at("position"), 3);
  EXPECT_EQ(v.comps.at("velocity"), 3);
  EXPECT_EQ(v.types.at("id"), "UInt32");
  const auto conn = as<std::uint32_t>(v.arrays.at("connectivity")), offs = as<std::uint32_t>(v.arrays.at("offsets"));
  ASSERT_EQ(conn.size(), n);
  ASSERT_EQ(offs.size(), n);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(conn[i], i);
    EXPECT_EQ(offs[i], i + 1);
  }
}

}  // namespace

// ---- atomic files and collectives ----

TEST(AtomicFile, RenamesOnlyOnCommitAndRemovesTheTemporaryOtherwise) {
  const std::string dir = sharedDir("atomic");
  if (world().root()) {
    const std::string path = dir + "/a.txt";
    {
      io::AtomicFile f(path);
      f.write(std::string("half"));
      EXPECT_TRUE(fs::exists(f.tempPath()));
      EXPECT_FALSE(fs::exists(path));
    }
    EXPECT_FALSE(fs::exists(path));
    EXPECT_TRUE(leftovers(dir).empty());
    {
      io::AtomicFile f(path);
      f.write(std::string("whole"));
      f.close();
      EXPECT_FALSE(fs::exists(path));
      f.commit();
    }
    EXPECT_EQ(readText(path), "whole");
    EXPECT_TRUE(leftovers(dir).empty());
  }
  removeShared(dir);
}

TEST(Collective, AgreeThrowsTheSameErrorOnEveryRank) {
  const Comm c = world();
  const int failing = c.size - 1;
  expectThrowWith([&] { agree(c, c.rank == failing ? "disk on fire" : ""); }, "disk on fire");
  EXPECT_NO_THROW(agree(c, ""));
  const RankOffset o = exclusiveOffset(c, std::uint64_t(c.rank + 1));
  EXPECT_EQ(o.offset, std::uint64_t(c.rank) * (c.rank + 1) / 2);
  EXPECT_EQ(o.total, std::uint64_t(c.size) * (c.size + 1) / 2);
}

// ---- VTK XML ----

TEST(VtkWriter, RefusesANameThatCannotNameFiles) {
  expectThrowWith([] { io::makeVtkWriter(fs::temp_directory_path().string(), "a&b", world()); }, "contains '&'");
  expectThrowWith([] { io::makeVtkWriter(fs::temp_directory_path().string(), "a/b", world()); }, "contains '/'");
}

TEST(VtkWriter, EachRankWritesAPieceThatReadsBackExactly) {
  const Comm c = world();
  const std::string dir = sharedDir("vtk_piece");
  const TestGrid g(c.size);
  auto w = io::makeVtkWriter(dir, "snap", c);
  w->write(g.block(c.rank), {3, 0.125, "[scene]\n"});
  MPI_Barrier(c.comm);
  if (c.root()) {
    if (c.size == 1) {
      expectVtpHolds(dir + "/snap_00000003.vtp", g.block(0));
      EXPECT_FALSE(fs::exists(dir + "/snap_00000003.pvtp"));
    } else {
      const std::string pv = readText(dir + "/snap_00000003.pvtp");
      EXPECT_NE(pv.find("<VTKFile type=\"PPolyData\""), std::string::npos);
      EXPECT_EQ(count(pv, "<Piece Source="), c.size);
      for (const char* name : {"velocity", "density", "pressure", "id", "position"})
        EXPECT_NE(pv.find(std::string("Name=\"") + name + "\""), std::string::npos) << name;
      for (int r = 0; r < c.size; ++r) {
        const std::string piece = "snap_00000003_r" + std::to_string(r) + ".vtp";
        EXPECT_NE(pv.find("<Piece Source=\"" + piece + "\"/>"), std::string::npos) << piece;
        expectVtpHolds(dir + "/" + piece, g.block(r));
      }
    }
    EXPECT_EQ(w->files(), (std::vector<std::string>{c.size == 1 ? "snap_00000003.vtp" : "snap_00000003.pvtp", "snap.pvd"}));
    const VtpFile v = readVtp(dir + "/" + (c.size == 1 ? "snap_00000003.vtp" : "snap_00000003_r0.vtp"));
    EXPECT_NE(v.header.find(">0.125</DataArray>"), std::string::npos);
    EXPECT_TRUE(leftovers(dir).empty());
  }
  removeShared(dir);
}

TEST(VtkWriter, PvdListsEverySnapshotAndContinuesAfterARestart) {
  const Comm c = world();
  const std::string dir = sharedDir("vtk_pvd");
  const TestGrid g(c.size);
  const std::string ext = c.size == 1 ? ".vtp" : ".pvtp";
  {
    auto w = io::makeVtkWriter(dir, "run", c);
    for (long step : {0L, 10L, 20L, 30L}) w->write(g.block(c.rank), {step, step * 0.001, ""});
    if (c.root()) {
      const std::string pvd = readText(dir + "/run.pvd");
      EXPECT_EQ(count(pvd, "<DataSet "), 4);
      for (long step : {0L, 10L, 20L, 30L}) {
        char name[64];
        std::snprintf(name, sizeof name, "run_%08ld%s", step, ext.c_str());
        EXPECT_NE(pvd.find(std::string("file=\"") + name + "\""), std::string::npos) << name;
        EXPECT_TRUE(fs::exists(dir + "/" + name));
      }
      EXPECT_NE(pvd.find("timestep=\"0.01\""), std::string::npos) << pvd;
      EXPECT_EQ(w->files().size(), 5u);
      EXPECT_EQ(w->files().back(), "run.pvd");
    }
  }
  {
    // A restart from a checkpoint at step 10: the series keeps 0 and 10, then 20 is rewritten.
    auto w = io::makeVtkWriter(dir, "run", c);
    w->continueSeries(10);
    w->write(g.block(c.rank), {20, 0.02, ""});
    if (c.root()) {
      const std::string pvd = readText(dir + "/run.pvd");
      EXPECT_EQ(count(pvd, "<DataSet "), 3) << pvd;
      EXPECT_EQ(pvd.find("run_00000030"), std::string::npos) << pvd;
      EXPECT_EQ(w->files().size(), 4u);
    }
  }
  removeShared(dir);
}

TEST(VtkWriter, AFailedWriteLeavesNoFileThatLooksComplete) {
  const Comm c = world();
  const std::string dir = sharedDir("vtk_fail");
  const TestGrid g(c.size);
  auto w = io::makeVtkWriter(dir, "snap", c);
  w->write(g.block(c.rank), {1, 0.001, ""});
  // The snapshot's name is taken by a folder: the rename fails (on rank 0 only, when P > 1).
  const std::string blocked = dir + "/" + (c.size == 1 ? "snap_00000002.vtp" : "snap_00000002_r0.vtp");
  if (c.root()) fs::create_directories(blocked + "/x");
  MPI_Barrier(c.comm);
  expectThrowWith([&] { w->write(g.block(c.rank), {2, 0.002, ""}); }, "snap_00000002");
  MPI_Barrier(c.comm);
  if (c.root()) {
    EXPECT_TRUE(fs::is_directory(blocked));
    EXPECT_TRUE(leftovers(dir).empty());
    for (int r = 1; r < c.size; ++r) EXPECT_FALSE(fs::exists(dir + "/snap_00000002_r" + std::to_string(r) + ".vtp"));
    EXPECT_FALSE(fs::exists(dir + "/snap_00000002.pvtp"));
    EXPECT_EQ(readText(dir + "/snap.pvd").find("snap_00000002"), std::string::npos);
  }
  // The folder disappears under the writer.
  MPI_Barrier(c.comm);
  if (c.root()) fs::remove_all(dir);
  MPI_Barrier(c.comm);
  expectThrowWith([&] { w->write(g.block(c.rank), {3, 0.003, ""}); }, "cannot create");
  MPI_Barrier(c.comm);
  if (c.root()) EXPECT_FALSE(fs::exists(dir));
  removeShared(dir);
}

// ---- the background writer (io/async_writer.hpp) ----

std::map<std::string, std::string> filesOf(const std::string& dir) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::directory_iterator(dir)) m[e.path().filename().string()] = readText(e.path().string());
  return m;
}

TEST(AsyncWriter, WritesTheSameFilesAsTheWriterItWraps) {
  const Comm c = world();
  ASSERT_TRUE(io::backgroundWritesAvailable()) << "MPI was not initialised with MPI_THREAD_MULTIPLE";
  const std::string syncDir = sharedDir("async_ref"), asyncDir = sharedDir("async_bg");
  std::vector<TestGrid> grids;
  for (unsigned seed : {1u, 2u, 3u}) grids.emplace_back(c.size, seed);
  {
    auto ref = io::makeVtkWriter(syncDir, "snap", c);
    io::AsyncSnapshotWriter bg(c, [&](const Comm& d) { return io::makeVtkWriter(asyncDir, "snap", d); });
    for (long i = 0; i < 3; ++i) {
      ref->write(grids[std::size_t(i)].block(c.rank), {10 * i, 0.01 * double(i), "[scene]\n"});
      HostState mine = grids[std::size_t(i)].block(c.rank);
      bg.write(std::move(mine), {10 * i, 0.01 * double(i), "[scene]\n"});  // returns before the file is written
    }
    bg.drain();
    EXPECT_EQ(bg.files(), ref->files());
    EXPECT_GT(bg.writeMs(), 0.0);
  }
  MPI_Barrier(c.comm);
  if (c.root()) {
    const auto a = filesOf(syncDir), b = filesOf(asyncDir);
    EXPECT_EQ(a.size(), std::size_t(c.size == 1 ? 4 : 3 * (c.size + 1) + 1));
    ASSERT_EQ(a.size(), b.size());
    for (const auto& [name, text] : a) {
      ASSERT_TRUE(b.count(name)) << name << " missing from the background writer's folder";
      EXPECT_TRUE(b.at(name) == text) << name << " differs";
    }
    expectVtpHolds(asyncDir + "/" + (c.size == 1 ? "snap_00000020.vtp" : "snap_00000020_r0.vtp"), grids[2].block(0));
  }
  removeShared(syncDir);
  removeShared(asyncDir);
}

TEST(AsyncWriter, AFailedBackgroundWriteSurfacesAtTheNextCallOnEveryRank) {
  const Comm c = world();
  ASSERT_TRUE(io::backgroundWritesAvailable()) << "MPI was not initialised with MPI_THREAD_MULTIPLE";
  const std::string dir = sharedDir("async_fail");
  const TestGrid g(c.size);
  io::AsyncSnapshotWriter w(c, [&](const Comm& d) { return io::makeVtkWriter(dir, "snap", d); });
  w.write(g.block(c.rank), {1, 0.001, ""});
  w.drain();
  // The folder disappears under the writer: the next write fails in the writer thread, and the
  // call after it says so.
  MPI_Barrier(c.comm);
  if (c.root()) fs::remove_all(dir);
  MPI_Barrier(c.comm);
  w.write(g.block(c.rank), {2, 0.002, ""});
  expectThrowWith([&] { w.drain(); }, "cannot create");
  // Reported once: a second drain has nothing to report; the next write fails again (no folder).
  w.drain();
  expectThrowWith([&] { w.write(g.block(c.rank), {3, 0.003, ""}), w.drain(); }, "cannot create");
  MPI_Barrier(c.comm);
  if (c.root()) EXPECT_FALSE(fs::exists(dir));
  removeShared(dir);
}

#if NGRID_HAVE_HDF5

namespace {

// ---- HDF5 reading with the plain C API, serial, on rank 0 ----

struct H5File {
  hid_t id;
  explicit H5File(const std::string& path) : id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)) {
    EXPECT_GE(id, 0) << path;
  }
  ~H5File() {
    if (id >= 0) H5Fclose(id);
  }
};

std::vector<hsize_t> dimsOf(hid_t file, const char* name) {
  const hid_t d = H5Dopen2(file, name, H5P_DEFAULT);
  EXPECT_GE(d, 0) << name;
  const hid_t s = H5Dget_space(d);
  std::vector<hsize_t> dims(H5Sget_simple_extent_ndims(s));
  H5Sget_simple_extent_dims(s, dims.data(), nullptr);
  H5Sclose(s);
  H5Dclose(d);
  return dims;
}

template <class T>
std::vector<T> readAll(hid_t file, const char* name, hid_t memType, hid_t expectFileType) {
  const hid_t d = H5Dopen2(file, name, H5P_DEFAULT);
  EXPECT_GE(d, 0) << name;
  const hid_t t = H5Dget_type(d);
  EXPECT_GT(H5Tequal(t, expectFileType), 0) << name;
  H5Tclose(t);
  const hid_t s = H5Dget_space(d);
  const hssize_t n = H5Sget_simple_extent_npoints(s);
  H5Sclose(s);
  std::vector<T> v(static_cast<std::size_t>(n));
  if (n > 0) EXPECT_GE(H5Dread(d, memType, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0) << name;
  H5Dclose(d);
  return v;
}

std::string readStringAttr(hid_t obj, const char* name) {
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  EXPECT_GE(a, 0) << name;
  const hid_t t = H5Aget_type(a);
  std::string s(H5Tget_size(t), '\0');
  H5Aread(a, t, s.data());
  H5Tclose(t);
  H5Aclose(a);
  return s.substr(0, s.find('\0'));
}

template <class T>
T readScalarAttr(hid_t obj, const char* name, hid_t memType) {
  T v{};
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  EXPECT_GE(a, 0) << name;
  EXPECT_GE(H5Aread(a, memType, &v), 0);
  H5Aclose(a);
  return v;
}

void expectSnapshotHolds(const std::string& path, const Expected& e, long step, double time, const std::string& scene) {
  H5File f(path);
  const hsize_t n = e.id.size();
  EXPECT_EQ(dimsOf(f.id, "position"), (std::vector<hsize_t>{n, 3}));
  EXPECT_EQ(dimsOf(f.id, "velocity"), (std::vector<hsize_t>{n, 3}));
  EXPECT_EQ(dimsOf(f.id, "density"), (std::vector<hsize_t>{n}));
  EXPECT_EQ(dimsOf(f.id, "pressure"), (std::vector<hsize_t>{n}));
  EXPECT_EQ(dimsOf(f.id, "id"), (std::vector<hsize_t>{n}));
  EXPECT_TRUE(sameBits(readAll<float>(f.id, "position", H5T_NATIVE_FLOAT, H5T_IEEE_F32LE), e.pos));
  EXPECT_TRUE(sameBits(readAll<float>(f.id, "velocity", H5T_NATIVE_FLOAT, H5T_IEEE_F32LE), e.vel));
  EXPECT_TRUE(sameBits(readAll<float>(f.id, "density", H5T_NATIVE_FLOAT, H5T_IEEE_F32LE), e.rho));
  EXPECT_TRUE(sameBits(readAll<float>(f.id, "pressure", H5T_NATIVE_FLOAT, H5T_IEEE_F32LE), e.pr));
  EXPECT_TRUE(sameBits(readAll<std::uint32_t>(f.id, "id", H5T_NATIVE_UINT32, H5T_STD_U32LE), e.id));
  EXPECT_EQ(readScalarAttr<double>(f.id, "time", H5T_NATIVE_DOUBLE), time);
  EXPECT_EQ(readScalarAttr<std::int64_t>(f.id, "step", H5T_NATIVE_INT64), step);
  EXPECT_EQ(readScalarAttr<std::uint64_t>(f.id, "particles", H5T_NATIVE_UINT64), n);
  EXPECT_EQ(readStringAttr(f.id, "units"), "SI: m, m/s, kg/m^3, Pa");
  EXPECT_EQ(readStringAttr(f.id, "scene"), scene);
}

// Every <DataItem Format="HDF"> of an XDMF file names an existing dataset of the stated size.
void expectXdmfMatchesItsFiles(const std::string& dir, const std::string& xmf, int expectedItems) {
  const std::string text = readText(dir + "/" + xmf);
  int items = 0;
  for (std::size_t p = text.find("<DataItem"); p != std::string::npos; p = text.find("<DataItem", p + 1)) {
    ++items;
    EXPECT_EQ(xmlAttr(text, "<DataItem", "Format", p), "HDF");
    const std::string dims = xmlAttr(text, "<DataItem", "Dimensions", p);
    const std::size_t b = text.find('>', p) + 1, e = text.find("</DataItem>", b);
    const std::string ref = text.substr(b, e - b);
    const std::size_t colon = ref.find(":/");
    ASSERT_NE(colon, std::string::npos) << ref;
    H5File f(dir + "/" + ref.substr(0, colon));
    const std::vector<hsize_t> d = dimsOf(f.id, ref.substr(colon + 2).c_str());
    std::string actual;
    for (hsize_t v : d) actual += (actual.empty() ? "" : " ") + std::to_string(v);
    EXPECT_EQ(dims, actual) << ref;
    const std::string type = xmlAttr(text, "<DataItem", "NumberType", p);
    const std::string set = ref.substr(colon + 2);
    EXPECT_EQ(type, set == "id" ? "UInt" : set == "type" ? "UChar" : "Float") << ref;
    EXPECT_EQ(xmlAttr(text, "<DataItem", "Precision", p), set == "type" ? "1" : "4") << ref;
  }
  EXPECT_EQ(items, expectedItems) << text;
}

io::CheckpointData checkpointOf(const TestGrid& g, int rank, long step) {
  io::CheckpointData d;
  d.state = g.block(rank);
  d.cellOffset = g.offset[rank];
  d.step = step;
  d.time = step * 1.25e-4;
  d.nextRelayoutTry = step + 17;
  d.relayoutBackoff = 2 * step + 5;
  d.scene = "[run]\nsteps = " + std::to_string(step) + "\n";
  return d;
}

// A copy of `src` with `bytes` at `offset` flipped, or cut to `size` bytes (rank 0).
void damage(const std::string& src, const std::string& dst, long offset, long size) {
  fs::copy_file(src, dst, fs::copy_options::overwrite_existing);
  if (size >= 0) fs::resize_file(dst, std::uintmax_t(size));
  if (offset >= 0) {
    std::fstream f(dst, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(offset);
    char b = 0;
    f.read(&b, 1);
    b = char(b ^ 0x5a);
    f.seekp(offset);
    f.write(&b, 1);
  }
}

// The file offset of a dataset's data (contiguous layout).
long dataOffset(const std::string& path, const char* dset) {
  H5File f(path);
  const hid_t d = H5Dopen2(f.id, dset, H5P_DEFAULT);
  const haddr_t a = H5Dget_offset(d);
  H5Dclose(d);
  return long(a);
}

template <class T>
void rewriteAttr(const std::string& path, const char* name, hid_t memType, const T& value) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t a = H5Aopen(f, name, H5P_DEFAULT);
  ASSERT_GE(a, 0);
  H5Awrite(a, memType, &value);
  H5Aclose(a);
  H5Fclose(f);
}

void rewriteStringAttr(const std::string& path, const char* name, const std::string& value) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  H5Adelete(f, name);
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, value.size() + 1);
  const hid_t s = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(f, name, t, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, t, value.c_str());
  H5Aclose(a);
  H5Sclose(s);
  H5Tclose(t);
  H5Fclose(f);
}

}  // namespace

// ---- parallel HDF5 snapshots ----

TEST(Hdf5Writer, EveryRankWritesItsRowsAndEveryValueReadsBack) {
  const Comm c = world();
  const std::string dir = sharedDir("h5_snap");
  const TestGrid g(c.size);
  const std::string scene = "# dam\n[fluid]\nspacing = 0.02\n";
  auto w = io::makeHdf5Writer(dir, "snap", c);
  w->write(g.block(c.rank), {7, 0.0123, c.root() ? scene : "ignored: rank 0's is used"});
  MPI_Barrier(c.comm);
  if (c.root()) {
    expectSnapshotHolds(dir + "/snap_00000007.h5", Expected(g.all), 7, 0.0123, scene);
    EXPECT_TRUE(leftovers(dir).empty());
    EXPECT_EQ(w->files(), (std::vector<std::string>{"snap_00000007.h5", "snap_00000007.xmf", "snap.xmf"}));
  }
  removeShared(dir);
}

// The parallel HDF5 writer driven from the background writer's thread, on its duplicate
// communicator, while this thread makes MPI calls of its own on the world communicator.
TEST(Hdf5Writer, WritesFromTheBackgroundThreadWhileTheRunTalks) {
  const Comm c = world();
  ASSERT_TRUE(io::backgroundWritesAvailable()) << "MPI was not initialised with MPI_THREAD_MULTIPLE";
  const std::string dir = sharedDir("h5_async");
  const TestGrid g(c.size), h(c.size, 9);
  const std::string scene = "# async\n";
  {
    io::AsyncSnapshotWriter w(c, [&](const Comm& d) { return io::makeHdf5Writer(dir, "snap", d); });
    w.write(g.block(c.rank), {5, 0.005, scene});
    double sum = 0;
    for (int i = 0; i < 200; ++i) sum += sumOverRanks(c, 1.0);  // the run's own collectives meanwhile
    EXPECT_EQ(sum, 200.0 * c.size);
    w.write(h.block(c.rank), {6, 0.006, scene});
    w.drain();
    if (c.root())
      EXPECT_EQ(w.files(), (std::vector<std::string>{"snap_00000005.h5", "snap_00000005.xmf", "snap_00000006.h5",
                                                     "snap_00000006.xmf", "snap.xmf"}));
  }
  MPI_Barrier(c.comm);
  if (c.root()) {
    expectSnapshotHolds(dir + "/snap_00000005.h5", Expected(g.all), 5, 0.005, scene);
    expectSnapshotHolds(dir + "/snap_00000006.h5", Expected(h.all), 6, 0.006, scene);
    EXPECT_TRUE(leftovers(dir).empty());
  }
  removeShared(dir);
}

TEST(Hdf5Writer, XdmfReferencesTheRightDatasetsAndSizes) {
  const Comm c = world();
  const std::string dir = sharedDir("h5_xdmf");
  const TestGrid g(c.size);
  auto w = io::makeHdf5Writer(dir, "snap", c);
  for (long step : {0L, 5L, 10L}) w->write(g.block(c.rank), {step, step * 0.5, ""});
  MPI_Barrier(c.comm);
  if (c.root()) {
    const std::string n = std::to_string(g.all.nReal);
    for (const char* xmf : {"snap_00000000.xmf", "snap_00000005.xmf", "snap_00000010.xmf"}) {
      expectXdmfMatchesItsFiles(dir, xmf, 7);
      const std::string text = readText(dir + "/" + xmf);
      // Every particle a vertex cell, its connectivity the id dataset (ParaView's Xdmf3 reader
      // makes no cells without one).
      const std::size_t topo = text.find("<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" + n +
                                         "\" NodesPerElement=\"1\">");
      ASSERT_NE(topo, std::string::npos) << text;
      const std::size_t topoEnd = text.find("</Topology>", topo);
      ASSERT_NE(topoEnd, std::string::npos);
      EXPECT_NE(text.substr(topo, topoEnd - topo).find(".h5:/id</DataItem>"), std::string::npos) << text;
      EXPECT_NE(text.find("<Geometry GeometryType=\"XYZ\">"), std::string::npos);
      for (const char* a : {"velocity\" AttributeType=\"Vector", "density\" AttributeType=\"Scalar",
                            "pressure\" AttributeType=\"Scalar", "id\" AttributeType=\"Scalar"})
        EXPECT_NE(text.find(std::string("<Attribute Name=\"") + a), std::string::npos) << a;
    }
    EXPECT_NE(readText(dir + "/snap_00000005.xmf").find("<Time Value=\"2.5\"/>"), std::string::npos);
    // The series: a temporal collection of the three grids.
    expectXdmfMatchesItsFiles(dir, "snap.xmf", 21);
    const std::string series = readText(dir + "/snap.xmf");
    EXPECT_NE(series.find("GridType=\"Collection\" CollectionType=\"Temporal\""), std::string::npos);
    EXPECT_EQ(count(series, "<Grid Name=\"step_"), 3);
    EXPECT_EQ(count(series, "<Time Value="), 3);
    EXPECT_NE(series.find("snap_00000010.h5:/position"), std::string::npos);
    EXPECT_TRUE(leftovers(dir).empty());
  }
  removeShared(dir);
}

TEST(Hdf5Writer, SeriesContinuesAfterARestartAndReplacesLaterSnapshots) {
  const Comm c = world();
  const std::string dir = sharedDir("h5_series");
  const TestGrid g(c.size), g2(c.size, 2);
  {
    auto w = io::makeHdf5Writer(dir, "run", c);
    for (long step : {0L, 10L, 20L}) w->write(g.block(c.rank), {step, step * 0.1, ""});
  }
  auto w = io::makeHdf5Writer(dir, "run", c);
  w->continueSeries(10);
  w->write(g2.block(c.rank), {20, 2.0, "second run"});
  MPI_Barrier(c.comm);
  if (c.root()) {
    const std::string series = readText(dir + "/run.xmf");
    EXPECT_EQ(count(series, "<Grid Name=\"step_"), 3) << series;
    EXPECT_EQ(w->files().size(), 7u);
    expectSnapshotHolds(dir + "/run_00000020.h5", Expected(g2.all), 20, 2.0, "second run");
  }
  removeShared(dir);
}

TEST(Hdf5Writer, RanksWithoutParticlesAndLargeScenesAreFine) {
  const Comm c = world();
  const std::string dir = sharedDir("h5_empty");
  const TestGrid g(c.size);
  // Rank 0 holds nothing (on one rank: nothing at all); the scene is larger than 64 KiB.
  HostState mine = c.rank == 0 ? HostState{} : g.block(c.rank);
  mine.nReal = g.all.nReal;
  std::string scene;
  while (scene.size() < 200000) scene += "# a long comment to make the scene text large\n";
  auto w = io::makeHdf5Writer(dir, "snap", c);
  w->write(mine, {1, 1.0, scene});
  HostState expected;
  expected.nReal = g.all.nReal;
  for (int r = 1; r < c.size; ++r) {
    const HostState b = g.block(r);
    expected.posp.insert(expected.posp.end(), b.posp.begin(), b.posp.end());
    expected.veld.insert(expected.veld.end(), b.veld.begin(), b.veld.end());
    expected.id.insert(expected.id.end(), b.id.begin(), b.id.end());
  }
  MPI_Barrier(c.comm);
  if (c.root()) {
    expectSnapshotHolds(dir + "/snap_00000001.h5", Expected(expected), 1, 1.0, scene);
    expectXdmfMatchesItsFiles(dir, "snap_00000001.xmf", 6);
  }
  removeShared(dir);
}

TEST(Hdf5Writer, AFailedWriteLeavesNoFileThatLooksComplete) {
  const Comm c = world();
  const std::string dir = sharedDir("h5_fail");
  const TestGrid g(c.size);
  auto w = io::makeHdf5Writer(dir, "snap", c);
  w->write(g.block(c.rank), {1, 0.1, ""});
  // The target's name is taken by a folder: the file is written completely, the rename fails.
  if (c.root()) fs::create_directories(dir + "/snap_00000002.h5/x");
  MPI_Barrier(c.comm);
  expectThrowWith([&] { w->write(g.block(c.rank), {2, 0.2, ""}); }, "snap_00000002.h5");
  MPI_Barrier(c.comm);
  if (c.root()) {
    EXPECT_TRUE(fs::is_directory(dir + "/snap_00000002.h5"));
    EXPECT_FALSE(fs::exists(dir + "/snap_00000002.xmf"));
    EXPECT_EQ(readText(dir + "/snap.xmf").find("step_00000002"), std::string::npos);
    EXPECT_TRUE(leftovers(dir).empty());
  }
  // The folder disappears: the collective create fails on every rank with the reason.
  MPI_Barrier(c.comm);
  if (c.root()) fs::remove_all(dir);
  MPI_Barrier(c.comm);
  expectThrowWith([&] { w->write(g.block(c.rank), {3, 0.3, ""}); }, "HDF5 snapshot " + dir + "/snap_00000003.h5");
  MPI_Barrier(c.comm);
  if (c.root()) EXPECT_FALSE(fs::exists(dir));
  removeShared(dir);
}

// ---- checkpoints ----

TEST(Checkpoint, RoundTripIsBitIdentical) {
  const Comm c = world();
  const std::string dir = sharedDir("ckpt_rt");
  const std::string path = dir + "/ckpt.h5";
  const TestGrid g(c.size);
  io::writeCheckpoint(path, c, checkpointOf(g, c.rank, 40));
  const io::CheckpointData d = io::readCheckpoint(path, c, g.offset[c.rank], g.count[c.rank]);
  EXPECT_TRUE(test::sameState(d.state, g.block(c.rank)));
  EXPECT_EQ(d.cellOffset, g.offset[c.rank]);
  EXPECT_EQ(d.cells, g.all.size());
  EXPECT_EQ(d.step, 40);
  EXPECT_EQ(d.time, 40 * 1.25e-4);
  EXPECT_EQ(d.nextRelayoutTry, 57);
  EXPECT_EQ(d.relayoutBackoff, 85);
  EXPECT_EQ(d.scene, "[run]\nsteps = 40\n");
  EXPECT_EQ(d.version, buildInfo().version);
  if (c.root()) EXPECT_TRUE(leftovers(dir).empty());
  removeShared(dir);
}

TEST(Checkpoint, ReadsBackOnAnyDecomposition) {
  const Comm c = world();
  const std::string dir = sharedDir("ckpt_any");
  const std::string path = dir + "/ckpt.h5";
  const TestGrid g(c.size);
  io::writeCheckpoint(path, c, checkpointOf(g, c.rank, 3));
  // Every rank reads all of it (a restart on one rank of a run on P).
  const io::CheckpointData all = io::readCheckpoint(path, c);
  EXPECT_TRUE(test::sameState(all.state, g.all));
  // Equal blocks, unlike the writer's (a restart on another rank count).
  const std::uint64_t n = g.all.size(), per = n / c.size, off = per * c.rank;
  const std::uint64_t cnt = c.rank == c.size - 1 ? n - off : per;
  const io::CheckpointData part = io::readCheckpoint(path, c, off, cnt);
  EXPECT_EQ(part.state.size(), cnt);
  EXPECT_EQ(std::memcmp(part.state.posp.data(), g.all.posp.data() + off, cnt * 16), 0);
  EXPECT_EQ(std::memcmp(part.state.id.data(), g.all.id.data() + off, cnt * 4), 0);
  // Rank 0 reads all of it, the others nothing (a restart that scatters from rank 0).
  const io::CheckpointData root = io::readCheckpoint(path, c, 0, c.root() ? io::kRestOfGrid : 0);
  EXPECT_EQ(root.state.size(), c.root() ? g.all.size() : 0u);
  if (c.root()) EXPECT_TRUE(test::sameState(root.state, g.all));
  // The metadata alone.
  const io::CheckpointData info = io::readCheckpointInfo(path, c);
  EXPECT_EQ(info.state.dims, g.all.dims);
  EXPECT_EQ(info.state.nReal, g.all.nReal);
  EXPECT_EQ(info.state.size(), 0u);
  removeShared(dir);
}

TEST(Checkpoint, KeepsTheLastTwo) {
  const Comm c = world();
  const std::string dir = sharedDir("ckpt_two");
  const std::string path = dir + "/ckpt.h5", prev = dir + "/ckpt.prev.h5";
  EXPECT_EQ(io::previousCheckpointPath(path), prev);
  const TestGrid g(c.size);
  io::writeCheckpoint(path, c, checkpointOf(g, c.rank, 1));
  EXPECT_FALSE(fs::exists(prev));
  for (long step : {2L, 3L}) {
    io::writeCheckpoint(path, c, checkpointOf(g, c.rank, step));
    EXPECT_EQ(io::readCheckpointInfo(path, c).step, step);
    EXPECT_EQ(io::readCheckpointInfo(prev, c).step, step - 1);
  }
  MPI_Barrier(c.comm);
  if (c.root()) {
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 2);
  }
  removeShared(dir);
}

TEST(Checkpoint, DamagedOrForeignFilesGiveClearErrors) {
  const Comm c = world();
  const std::string dir = sharedDir("ckpt_bad");
  const std::string path = dir + "/ckpt.h5";
  const TestGrid g(c.size);
  io::writeCheckpoint(path, c, checkpointOf(g, c.rank, 5));
  const long size = long(fs::file_size(path));
  const long cells = dataOffset(path, "veld");
  if (c.root()) {
    damage(path, dir + "/truncated.h5", -1, size / 2);
    damage(path, dir + "/flipped.h5", cells + 37, -1);
    std::ofstream(dir + "/text.h5") << "not a checkpoint\n";
    const hid_t f = H5Fcreate((dir + "/other.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    H5Fclose(f);
    damage(path, dir + "/format.h5", -1, -1);
    rewriteAttr(dir + "/format.h5", "ngrid_checkpoint", H5T_NATIVE_INT64, std::int64_t(99));
    damage(path, dir + "/version.h5", -1, -1);
    rewriteStringAttr(dir + "/version.h5", "ngrid_version", "0.0.1");
  }
  MPI_Barrier(c.comm);
  expectThrowWith([&] { io::readCheckpoint(dir + "/missing.h5", c); }, "checkpoint " + dir + "/missing.h5: no such file");
  expectThrowWith([&] { io::readCheckpoint(dir + "/truncated.h5", c); }, "cannot open as HDF5");
  expectThrowWith([&] { io::readCheckpoint(dir + "/truncated.h5", c); }, "truncated");
  expectThrowWith([&] { io::readCheckpoint(dir + "/flipped.h5", c); }, "checksum mismatch");
  expectThrowWith([&] { io::readCheckpoint(dir + "/text.h5", c); }, "cannot open as HDF5");
  expectThrowWith([&] { io::readCheckpoint(dir + "/other.h5", c); }, "not an ngrid checkpoint");
  expectThrowWith([&] { io::readCheckpoint(dir + "/format.h5", c); }, "checkpoint format 99");
  expectThrowWith([&] { io::readCheckpoint(dir + "/version.h5", c); }, "written by ngrid 0.0.1");
  // anyVersion reads a checkpoint of another ngrid; an edited version is an edited attribute.
  io::CheckpointExpect any;
  any.anyVersion = true;
  EXPECT_TRUE(test::sameState(io::readCheckpoint(path, c, 0, io::kRestOfGrid, any).state, g.all));
  expectThrowWith([&] { io::readCheckpoint(dir + "/version.h5", c, 0, io::kRestOfGrid, any); },
                  "attributes checksum mismatch");
  io::CheckpointExpect count;
  count.particles = g.all.nReal + 1;
  expectThrowWith([&] { io::readCheckpoint(path, c, 0, io::kRestOfGrid, count); },
                  "holds " + std::to_string(g.all.nReal) + " particles, expected " + std::to_string(g.all.nReal + 1));
  expectThrowWith([&] { io::readCheckpoint(path, c, g.all.size() - 1, 2); }, "requested, the file holds");
  removeShared(dir);
}

// The attributes are covered by their own checksum (format 3 on) and checked for what a run can use.
TEST(Checkpoint, EditedDamagedOrImplausibleAttributesAreRefusedByName) {
  const Comm c = world();
  const std::string dir = sharedDir("ckpt_attrs");
  const std::string path = dir + "/ckpt.h5";
  const TestGrid g(c.size);
  io::writeCheckpoint(path, c, checkpointOf(g, c.rank, 5));
  if (c.root()) {
    damage(path, dir + "/step.h5", -1, -1);
    rewriteAttr(dir + "/step.h5", "step", H5T_NATIVE_INT64, std::int64_t(-1000));
    damage(path, dir + "/time.h5", -1, -1);
    rewriteAttr(dir + "/time.h5", "time", H5T_NATIVE_DOUBLE, 1.0);
    damage(path, dir + "/dims.h5", -1, -1);
    rewriteAttr(dir + "/dims.h5", "cells", H5T_NATIVE_UINT64, std::uint64_t(7));
    damage(path, dir + "/missing.h5", -1, -1);
    const hid_t f = H5Fopen((dir + "/missing.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    H5Adelete(f, "verlet_step");
    H5Fclose(f);
  }
  MPI_Barrier(c.comm);
  for (const char* edited : {"step.h5", "time.h5", "dims.h5"}) {
    expectThrowWith([&] { io::readCheckpoint(dir + "/" + edited, c); }, "attributes checksum mismatch");
    expectThrowWith([&] { io::readCheckpointInfo(dir + "/" + edited, c); }, "attributes checksum mismatch");
  }
  expectThrowWith([&] { io::readCheckpoint(dir + "/missing.h5", c); },
                  "a damaged or missing attribute: attribute verlet_step: missing");
  // Values that no run reaches, written as they are, refused on reading with the value.
  io::CheckpointData negative = checkpointOf(g, c.rank, 5);
  negative.step = -3;
  io::writeCheckpoint(dir + "/negative.h5", c, negative);
  expectThrowWith([&] { io::readCheckpoint(dir + "/negative.h5", c); }, "step -3 is negative");
  io::CheckpointData nan = checkpointOf(g, c.rank, 5);
  nan.time = std::nan("");
  io::writeCheckpoint(dir + "/nan.h5", c, nan);
  expectThrowWith([&] { io::readCheckpoint(dir + "/nan.h5", c); }, "is not a time a run reaches");
  io::CheckpointData step = checkpointOf(g, c.rank, 5);
  step.symplecticDt = -1e-4;
  io::writeCheckpoint(dir + "/dt.h5", c, step);
  expectThrowWith([&] { io::readCheckpoint(dir + "/dt.h5", c); }, "symplectic_dt -0.0001 s is not a time step");
  // Against the scene: the boundary particles and the model's Verlet memory.
  io::CheckpointExpect boundary;
  boundary.boundary = g.all.nBound + 1;
  expectThrowWith([&] { io::readCheckpoint(path, c, 0, io::kRestOfGrid, boundary); },
                  "boundary particles, the scene has " + std::to_string(g.all.nBound + 1));
  io::CheckpointExpect wcsph;
  wcsph.verletMemory = 1;
  expectThrowWith([&] { io::readCheckpoint(path, c, 0, io::kRestOfGrid, wcsph); }, "holds a Mueller state");
  // ... and the integrator that wrote the state (physics.integrator).
  io::CheckpointData verlet = checkpointOf(g, c.rank, 5);
  verlet.integrator = "verlet";
  io::writeCheckpoint(dir + "/verlet.h5", c, verlet);
  io::CheckpointExpect symplectic;
  symplectic.integrator = "symplectic";
  expectThrowWith([&] { io::readCheckpoint(dir + "/verlet.h5", c, 0, io::kRestOfGrid, symplectic); },
                  "holds a state of the verlet integrator, the scene runs symplectic (physics.integrator)");
  io::CheckpointExpect same;
  same.integrator = "verlet";
  EXPECT_EQ(io::readCheckpoint(dir + "/verlet.h5", c, 0, io::kRestOfGrid, same).integrator, "verlet");
  removeShared(dir);
}

// A rotation killed half-way leaves a link named after the previous checkpoint; the next run's
// clean-up finishes it or drops it, so that the two names never hold one checkpoint.
TEST(Checkpoint, AnInterruptedRotationIsFinishedOrDroppedAtTheNextStart) {
  const Comm c = world();
  const std::string dir = sharedDir("ckpt_rotation");
  const std::string path = dir + "/ckpt.h5", prev = dir + "/ckpt.prev.h5";
  const TestGrid g(c.size);
  for (long step : {1L, 2L, 3L}) io::writeCheckpoint(path, c, checkpointOf(g, c.rank, step));
  // A process that is gone: its PID names the stale files.
  long dead = 0;
  if (c.root()) {
    const pid_t child = fork();
    if (child == 0) _exit(0);
    waitpid(child, nullptr, 0);
    dead = child;
  }
  const std::string link = prev + ".tmp" + std::to_string(dead);
  MPI_Barrier(c.comm);
  if (c.root()) {
    // Killed after the link (step 1 of the rotation): the link is the current checkpoint itself.
    ASSERT_EQ(::link(path.c_str(), link.c_str()), 0);
    std::ofstream(dir + "/snap_00000010.vtp.tmp" + std::to_string(dead)) << "half a snapshot";
    std::ofstream(dir + "/mine.vtp.tmp" + std::to_string(::getpid())) << "a live process's";
    std::ofstream(dir + "/notes.tmpx") << "not a temporary name";
    EXPECT_EQ(io::cleanStaleTemporaries(dir).size(), 2u);
    EXPECT_FALSE(fs::exists(link));
    EXPECT_FALSE(fs::exists(dir + "/snap_00000010.vtp.tmp" + std::to_string(dead)));
    EXPECT_TRUE(fs::exists(dir + "/mine.vtp.tmp" + std::to_string(::getpid())));
    EXPECT_TRUE(fs::exists(dir + "/notes.tmpx"));
    fs::remove(dir + "/mine.vtp.tmp" + std::to_string(::getpid()));
    fs::remove(dir + "/notes.tmpx");
    // Killed after the new checkpoint took the name (step 2): the link holds the one before it.
    fs::copy_file(path, link);
    fs::copy_file(prev, path, fs::copy_options::overwrite_existing);  // stands in for a newer one
    const auto notes = io::cleanStaleTemporaries(dir);
    ASSERT_EQ(notes.size(), 1u);
    EXPECT_NE(notes[0].find("finished an interrupted checkpoint rotation"), std::string::npos) << notes[0];
    EXPECT_FALSE(fs::exists(link));
  }
  MPI_Barrier(c.comm);
  EXPECT_EQ(io::readCheckpointInfo(prev, c).step, 3);
  EXPECT_EQ(io::readCheckpointInfo(path, c).step, 2);
  removeShared(dir);
}

TEST(Checkpoint, AFailedWriteKeepsThePreviousCheckpoint) {
  const Comm c = world();
  const std::string dir = sharedDir("ckpt_fail");
  const std::string path = dir + "/ckpt.h5";
  const TestGrid g(c.size);
  io::writeCheckpoint(path, c, checkpointOf(g, c.rank, 1));
  // The last rank's block starts one cell late: a gap, refused before anything is written.
  io::CheckpointData bad = checkpointOf(g, c.rank, 2);
  if (c.rank == c.size - 1) {
    bad.cellOffset += 1;
    bad.state.posp.pop_back();
    bad.state.veld.pop_back();
    bad.state.id.pop_back();
  }
  expectThrowWith([&] { io::writeCheckpoint(path, c, bad); }, "do not tile the grid");
  // Fewer cells than the grid has.
  io::CheckpointData small = checkpointOf(g, c.rank, 2);
  small.state.dims.nz += 1;
  expectThrowWith([&] { io::writeCheckpoint(path, c, small); }, "cells, the ranks pass");
  // The rename fails: the previous checkpoint's name is taken by a non-empty folder.
  if (c.root()) fs::create_directories(dir + "/ckpt.prev.h5/x");
  MPI_Barrier(c.comm);
  expectThrowWith([&] { io::writeCheckpoint(path, c, checkpointOf(g, c.rank, 3)); }, "ckpt.prev.h5");
  const io::CheckpointData d = io::readCheckpoint(path, c);
  EXPECT_EQ(d.step, 1);
  EXPECT_TRUE(test::sameState(d.state, g.all));
  MPI_Barrier(c.comm);
  if (c.root()) EXPECT_TRUE(leftovers(dir).empty());
  // The folder disappears.
  MPI_Barrier(c.comm);
  if (c.root()) fs::remove_all(dir);
  MPI_Barrier(c.comm);
  expectThrowWith([&] { io::writeCheckpoint(path, c, checkpointOf(g, c.rank, 4)); }, "cannot create");
  MPI_Barrier(c.comm);
  if (c.root()) EXPECT_FALSE(fs::exists(dir));
  removeShared(dir);
}

TEST(Checkpoint, AParticleSetWithoutAGridRoundTrips) {
  const Comm c = world();
  const std::string dir = sharedDir("ckpt_set");
  const std::string path = dir + "/ckpt.h5";
  const TestGrid g(c.size);
  io::CheckpointData d = checkpointOf(g, c.rank, 9);
  d.state.dims = {};
  io::writeCheckpoint(path, c, d);
  const io::CheckpointData r = io::readCheckpoint(path, c, d.cellOffset, d.state.size());
  EXPECT_TRUE(test::sameState(r.state, d.state));
  removeShared(dir);
}

TEST(Checkpoint, ARestartedRunEqualsTheUninterruptedOneBitForBit) {
  // One simulation per rank (Comm::self), each with its own file.
  const std::string dir = sharedDir("ckpt_restart");
  const std::string path = dir + "/ckpt_r" + std::to_string(world().rank) + ".h5";
  const Scene scene = defaultScene({"physics.spacing=0.05"});
  SimulationOptions opt;
  opt.backend = "cpu";
  Simulation a(scene, opt);
  for (int i = 0; i < 25; ++i) a.advance();
  io::CheckpointData d;
  d.state = a.fetchWithList();  // the exact grid's pair list travels as its reference positions
  EXPECT_EQ(d.state.listRef.size(), d.state.size());
  static_cast<RunPoint&>(d) = a.point();  // where the run stands, as src/run_checkpoints.cpp writes it
  d.scene = scene.sourceText;
  io::writeCheckpoint(path, Comm::self(), d);
  for (int i = 0; i < 35; ++i) a.advance();  // through an Euler step (every 40th)

  Simulation b(scene, opt);
  io::CheckpointExpect expect;
  expect.particles = b.particles();
  const io::CheckpointData r = io::readCheckpoint(path, Comm::self(), 0, io::kRestOfGrid, expect);
  EXPECT_EQ(r.scene, scene.sourceText);
  EXPECT_TRUE(r.state.withPrev);
  EXPECT_EQ(r.state.nBound, d.state.nBound);
  b.restore(r, r.state);  // r is where the run stood (a RunPoint) and its state
  EXPECT_EQ(b.time(), r.time);
  while (b.step() < a.step()) b.advance();
  EXPECT_EQ(b.step(), 60);
  EXPECT_TRUE(test::sameState(a.fetch(), b.fetch()));
  EXPECT_FALSE(test::sameState(a.fetch(), d.state));  // the fluid moved after the checkpoint
  removeShared(dir);
}

TEST(Checkpoint, TheParticleKindSurvivesARestartAndFormat5IsRefused) {
  const std::string dir = sharedDir("ckpt_kinds");
  const std::string path = dir + "/ckpt_r" + std::to_string(world().rank) + ".h5";
  const Scene scene = defaultScene({"physics.spacing=0.05"});
  SimulationOptions opt;
  opt.backend = "cpu";
  Simulation a(scene, opt);
  for (int i = 0; i < 5; ++i) a.advance();
  const std::uint32_t nFluid = a.params().nFluid, nBound = a.particles() - nFluid;
  io::CheckpointData d;
  d.state = a.fetch();
  static_cast<RunPoint&>(d) = a.point();
  d.scene = scene.sourceText;
  io::writeCheckpoint(path, Comm::self(), d);
  const io::CheckpointData r = io::readCheckpoint(path, Comm::self());
  const test::KindCensus read = test::kindCensus(r.state, nFluid);
  EXPECT_EQ(read.wrong, 0);
  EXPECT_EQ(read.boundary, nBound);
  Simulation b(scene, opt);
  b.restore(r, r.state);
  const test::KindCensus restarted = test::kindCensus(b.fetch(), nFluid);
  EXPECT_EQ(restarted.wrong, 0);
  EXPECT_EQ(restarted.boundary, nBound);
  EXPECT_EQ(restarted.fluid, nFluid);
  // Format 5 stored plain ids, boundary particles told by their range: refused, saying why.
  const std::string old = dir + "/format5_r" + std::to_string(world().rank) + ".h5";
  damage(path, old, -1, -1);
  rewriteAttr(old, "ngrid_checkpoint", H5T_NATIVE_INT64, std::int64_t(5));
  expectThrowWith([&] { io::readCheckpoint(old, Comm::self()); }, "checkpoint format 5");
  expectThrowWith([&] { io::readCheckpoint(old, Comm::self()); }, "its ids carry no particle kind");
  removeShared(dir);
}

#else  // NGRID_HAVE_HDF5

TEST(Hdf5Writer, ABuildWithoutParallelHdf5SaysSo) {
  expectThrowWith([] { io::makeHdf5Writer(fs::temp_directory_path().string(), "x", world()); },
                  "this ngrid was built without parallel HDF5");
  expectThrowWith([] { io::readCheckpoint("x.h5", world()); }, "this ngrid was built without parallel HDF5");
}

#endif  // NGRID_HAVE_HDF5
