#include "checkpoint_attributes.hpp"

#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <type_traits>
#include <variant>

#include "hash_mix.hpp"
#include "hdf5_util.hpp"

namespace ngrid::io {

const char* const kCheckpointLayout =
    "posp = (x, y, z, pressure), veld = (vx, vy, vz, density), id = the particle code (bit 31 excluded, bits "
    "29-30 the kind: 0 fluid, 1 fixed boundary particle; bits 0-28 the id, >= particles: filler or void cell), "
    "prev (WCSPH only) = (vx, vy, vz, density) of the step before; SI units; cell index i + nx (j + ny k)";

namespace {

using Record = CheckpointAttributes;

// Where an attribute's value lives: a member of the record, or of the record's RunPoint.
using Field = std::variant<std::int64_t Record::*, std::uint64_t Record::*, std::string Record::*,
                           std::vector<std::int64_t> Record::*, long RunPoint::*, int RunPoint::*, double RunPoint::*>;

struct AttributeRow {
  const char* name;
  Field field;
  // Why a run cannot use the value ("" when it can), the rows above checked already; null: any value.
  std::string (*implausible)(const Record&) = nullptr;
};

template <class... Parts>
std::string text(const Parts&... parts) {
  std::ostringstream os;
  (os << ... << parts);
  return os.str();
}

std::string negative(const char* name, long v) { return v < 0 ? text(name, " ", v, " is negative") : ""; }

// Every attribute but attributes_checksum. The order is format 4's: the attributes checksum takes
// the values in this order, and they are written and read in it.
constexpr AttributeRow kRows[] = {
    {"ngrid_checkpoint", &Record::format},
    {"ngrid_version", &Record::version},
    {"layout", &Record::layout},
    {"scene", &Record::scene},
    {"grid_dims", &Record::dims,
     [](const Record& a) -> std::string {
       if (a.dims.size() != 3) return text("grid_dims holds ", a.dims.size(), " values, expected 3");
       const bool positive = a.dims[0] > 0 && a.dims[1] > 0 && a.dims[2] > 0;
       const bool none = a.dims[0] == 0 && a.dims[1] == 0 && a.dims[2] == 0;
       if (!positive && !none)
         return text("grid_dims ", a.dims[0], " x ", a.dims[1], " x ", a.dims[2], " are not positive");
       return "";
     }},
    {"cells", &Record::cells,
     [](const Record& a) -> std::string {
       if (a.dims[0] > 0 && double(a.dims[0]) * double(a.dims[1]) * double(a.dims[2]) != double(a.cells))
         return text("grid ", a.dims[0], " x ", a.dims[1], " x ", a.dims[2], " does not match its ", a.cells, " cells");
       return "";
     }},
    {"particles", &Record::particles,
     [](const Record& a) -> std::string {
       if (a.particles == 0 || a.particles > a.cells || a.particles >= (std::uint64_t(1) << 32))
         return text(a.particles, " particles in ", a.cells, " cells");
       return "";
     }},
    {"boundary_particles", &Record::boundary,
     [](const Record& a) -> std::string {
       return a.boundary > a.particles ? text(a.boundary, " boundary particles of ", a.particles) : "";
     }},
    {"checksum", &Record::checksum},
    {"verlet_memory", &Record::verletMemory,
     [](const Record& a) -> std::string {
       const std::int64_t v = a.verletMemory;
       return v != 0 && v != 1 ? text("verlet_memory ", v, " is not 0 or 1") : "";
     }},
    {"integrator", &Record::integrator},
    {"verlet_step", &RunPoint::verletStep,
     [](const Record& a) -> std::string {
       const int v = a.point.verletStep;
       return v < 0 || v > 100000 ? text("verlet_step ", v, " is out of range") : "";
     }},
    {"symplectic_dt", &RunPoint::symplecticDt,
     [](const Record& a) -> std::string {
       const double dt = a.point.symplecticDt;
       return !std::isfinite(dt) || dt < 0 ? text("symplectic_dt ", dt, " s is not a time step") : "";
     }},
    {"step", &RunPoint::step, [](const Record& a) { return negative("step", a.point.step); }},
    {"next_relayout_try", &RunPoint::nextRelayoutTry,
     [](const Record& a) { return negative("the re-layout schedule's next_relayout_try", a.point.nextRelayoutTry); }},
    {"relayout_backoff", &RunPoint::relayoutBackoff,
     [](const Record& a) { return negative("the re-layout schedule's relayout_backoff", a.point.relayoutBackoff); }},
    {"time", &RunPoint::time,
     [](const Record& a) -> std::string {
       const double t = a.point.time;
       return !std::isfinite(t) || t < 0 ? text("time ", t, " s is not a time a run reaches") : "";
     }},
};
constexpr const char* kAttributesChecksum = "attributes_checksum";

// The first rows say what file this is.
constexpr std::size_t kIdentityRows = 2;
static_assert(std::string_view(kRows[0].name) == "ngrid_checkpoint" &&
              std::string_view(kRows[1].name) == "ngrid_version");

template <class T>
T& valueOf(Record& a, T Record::*m) { return a.*m; }
template <class T>
T& valueOf(Record& a, T RunPoint::*m) { return a.point.*m; }
template <class T>
const T& valueOf(const Record& a, T Record::*m) { return a.*m; }
template <class T>
const T& valueOf(const Record& a, T RunPoint::*m) { return a.point.*m; }

template <class T>
constexpr bool kSignedInteger = std::is_integral_v<T> && std::is_signed_v<T>;

// ---- the hash: every signed integer as its 64-bit two's complement, a double as its bits, a text
// or a list as its length and then its elements.
void addToHash(std::uint64_t& h, std::uint64_t v) { h = mix(h ^ v); }
template <class I, std::enable_if_t<kSignedInteger<I>, int> = 0>
void addToHash(std::uint64_t& h, I v) { addToHash(h, std::uint64_t(std::int64_t(v))); }
void addToHash(std::uint64_t& h, double v) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, 8);
  addToHash(h, bits);
}
void addToHash(std::uint64_t& h, const std::string& t) {
  addToHash(h, std::uint64_t(t.size()));
  for (unsigned char c : t) addToHash(h, std::uint64_t(c));
}
void addToHash(std::uint64_t& h, const std::vector<std::int64_t>& v) {
  addToHash(h, std::uint64_t(v.size()));
  for (std::int64_t x : v) addToHash(h, x);
}

// ---- the file's types: signed integers int64, grid_dims int32.
void writeValue(hid_t f, const char* name, std::uint64_t v) { h5::writeAttr(f, name, v); }
template <class I, std::enable_if_t<kSignedInteger<I>, int> = 0>
void writeValue(hid_t f, const char* name, I v) { h5::writeAttr(f, name, std::int64_t(v)); }
void writeValue(hid_t f, const char* name, double v) { h5::writeAttr(f, name, v); }
void writeValue(hid_t f, const char* name, const std::string& v) { h5::writeAttr(f, name, v); }
void writeValue(hid_t f, const char* name, const std::vector<std::int64_t>& v) {
  std::vector<std::int32_t> narrow;
  for (std::int64_t x : v) narrow.push_back(std::int32_t(x));
  h5::writeAttr(f, name, narrow);
}

void readValue(hid_t f, const char* name, std::uint64_t& v) { v = h5::readAttrUInt(f, name); }
template <class I, std::enable_if_t<kSignedInteger<I>, int> = 0>
void readValue(hid_t f, const char* name, I& v) {
  const std::int64_t stored = h5::readAttrInt(f, name);
  if constexpr (sizeof(I) < sizeof(std::int64_t))
    if (stored < std::numeric_limits<I>::min() || stored > std::numeric_limits<I>::max())
      throw std::runtime_error(std::string("attribute ") + name + ": " + std::to_string(stored) + " is out of range");
  v = I(stored);
}
void readValue(hid_t f, const char* name, double& v) { v = h5::readAttrDouble(f, name); }
void readValue(hid_t f, const char* name, std::string& v) { v = h5::readAttrString(f, name); }
void readValue(hid_t f, const char* name, std::vector<std::int64_t>& v) { v = h5::readAttrInts(f, name); }

void readRows(hid_t file, Record& a, std::size_t from, std::size_t to) {
  for (std::size_t r = from; r < to; ++r)
    std::visit([&](auto field) { readValue(file, kRows[r].name, valueOf(a, field)); }, kRows[r].field);
}

}  // namespace

std::uint64_t attributesHash(const CheckpointAttributes& a) {
  std::uint64_t h = mix(0x6e67726964ull);
  for (const AttributeRow& row : kRows) std::visit([&](auto field) { addToHash(h, valueOf(a, field)); }, row.field);
  return h;
}

void writeAttributes(hid_t file, const CheckpointAttributes& a) {
  for (const AttributeRow& row : kRows)
    std::visit([&](auto field) { writeValue(file, row.name, valueOf(a, field)); }, row.field);
  h5::writeAttr(file, kAttributesChecksum, attributesHash(a));
}

void readIdentity(hid_t file, CheckpointAttributes& a) { readRows(file, a, 0, kIdentityRows); }

std::uint64_t readOtherAttributes(hid_t file, CheckpointAttributes& a) {
  readRows(file, a, kIdentityRows, std::size(kRows));
  return h5::readAttrUInt(file, kAttributesChecksum);
}

std::string implausible(const CheckpointAttributes& a) {
  for (const AttributeRow& row : kRows) {
    if (!row.implausible) continue;
    const std::string why = row.implausible(a);
    if (!why.empty()) return why;
  }
  return "";
}

}  // namespace ngrid::io
