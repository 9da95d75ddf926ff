#include "scene.hpp"

#include <cmath>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <toml++/toml.h>

namespace ngrid {
namespace {

[[noreturn]] void fail(const std::string& origin, const std::string& msg) {
  throw std::runtime_error("scene " + origin + ": " + msg);
}

std::string show(const toml::node& n) {
  std::ostringstream os;
  if (n.is_table()) os << "a table";
  else if (auto a = n.as_array()) os << *a;
  else if (auto s = n.as_string()) os << '"' << s->get() << '"';
  else n.visit([&](auto&& v) { os << v; });
  return os.str();
}

// Reads keys from a TOML table, remembering which ones were consumed so that leftovers are errors.
class Reader {
 public:
  Reader(const toml::table& root, std::string origin) : root_(root), origin_(std::move(origin)) {}

  const toml::node* find(const std::string& path) {
    used_.insert(path);
    return root_.at_path(path).node();
  }

  double number(const std::string& key, double def) {
    const toml::node* n = find(key);
    if (!n) return def;
    if (auto v = n->value<double>()) {
      if (!std::isfinite(*v)) fail(origin_, key + " must be finite, got " + show(*n));
      return *v;
    }
    fail(origin_, key + " must be a number, got " + show(*n));
  }
  long integer(const std::string& key, long def) {
    const toml::node* n = find(key);
    if (!n) return def;
    if (n->is_integer()) return static_cast<long>(n->as_integer()->get());
    fail(origin_, key + " must be an integer, got " + show(*n));
  }
  bool boolean(const std::string& key, bool def) {
    const toml::node* n = find(key);
    if (!n) return def;
    if (auto v = n->value<bool>()) return *v;
    fail(origin_, key + " must be true or false, got " + show(*n));
  }
  std::string string(const std::string& key, const std::string& def, std::initializer_list<const char*> allowed) {
    const toml::node* n = find(key);
    if (!n) return def;
    auto v = n->value<std::string>();
    if (!v) fail(origin_, key + " must be a string, got " + show(*n));
    if (allowed.size() == 0) return *v;
    std::string list;
    for (const char* a : allowed) {
      if (*v == a) return *v;
      list += std::string(list.empty() ? "" : ", ") + a;
    }
    fail(origin_, key + " must be one of " + list + ", got \"" + *v + "\"");
  }
  Vec3d vec3(const std::string& key, const Vec3d& def, bool required = false) {
    const toml::node* n = find(key);
    if (!n) {
      if (required) fail(origin_, key + " is required");
      return def;
    }
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3) fail(origin_, key + " must be an array of 3 numbers, got " + show(*n));
    Vec3d out{};
    for (int i = 0; i < 3; ++i) {
      auto v = (*a)[i].value<double>();
      if (!v || !std::isfinite(*v)) fail(origin_, key + " must be an array of 3 finite numbers, got " + show(*n));
      out[i] = *v;
    }
    return out;
  }
  void rejectUnknown(const toml::table& t, const std::string& prefix) {
    for (auto&& [k, v] : t) {
      std::string path = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
      if (auto sub = v.as_table()) {
        if (!used_.count(path) && !isKnownTable(path)) fail(origin_, "unknown key \"" + path + "\"");
        rejectUnknown(*sub, path);
      } else if (auto arr = v.as_array(); arr && arrayOfTables(path)) {
        for (std::size_t i = 0; i < arr->size(); ++i) {
          const toml::table* at = (*arr)[i].as_table();
          if (!at) fail(origin_, path + "[" + std::to_string(i) + "] must be a table");
          rejectUnknown(*at, path + "[" + std::to_string(i) + "]");
        }
      } else if (!used_.count(path)) {
        fail(origin_, "unknown key \"" + path + "\" = " + show(v));
      }
    }
  }
  const std::string& origin() const { return origin_; }

 private:
  static bool isKnownTable(const std::string& p) {
    static const std::set<std::string> known = {"box", "physics", "stencil", "grid", "run", "output"};
    return known.count(p) > 0;
  }
  static bool arrayOfTables(const std::string& p) { return p == "fluid"; }
  const toml::table& root_;
  std::string origin_;
  std::set<std::string> used_;
};

void positive(const std::string& origin, const std::string& key, double v, bool allowZero = false) {
  if (allowZero ? v < 0 : v <= 0) {
    std::ostringstream os;
    os << key << " must be " << (allowZero ? ">= 0" : "> 0") << ", got " << v;
    fail(origin, os.str());
  }
}

void applyOverride(toml::table& root, const std::string& origin, const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos || eq == 0)
    throw std::runtime_error("--set expects key=value, got \"" + kv + "\"");
  const std::string key = kv.substr(0, eq);
  std::string value = kv.substr(eq + 1);
  toml::table patch;
  try {
    patch = toml::parse(key + " = " + value);
  } catch (const toml::parse_error&) {
    // A bare word is taken as a string: --set run.neighbors=uniform.
    try {
      patch = toml::parse(key + " = \"" + value + "\"");
    } catch (const toml::parse_error& e) {
      throw std::runtime_error("--set " + kv + ": cannot parse: " + std::string(e.description()));
    }
  }
  (void)origin;
  // Merge the patch into root, creating tables on the way.
  std::function<void(toml::table&, const toml::table&)> merge = [&](toml::table& dst, const toml::table& src) {
    for (auto&& [k, v] : src) {
      if (auto st = v.as_table()) {
        toml::node* existing = dst.get(k);
        if (!existing || !existing->is_table()) dst.insert_or_assign(k, toml::table{});
        merge(*dst.get(k)->as_table(), *st);
      } else {
        dst.insert_or_assign(k, v);
      }
    }
  };
  merge(root, patch);
}

}  // namespace

Scene parseScene(const std::string& text, const std::string& origin, const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << "line " << e.source().begin.line << ", column " << e.source().begin.column << ": " << e.description();
    fail(origin, os.str());
  }
  for (const auto& kv : overrides) applyOverride(root, origin, kv);

  Reader r(root, origin);
  Scene s;
  s.name = r.string("name", s.name, {});
  s.boxMin = r.vec3("box.min", {}, true);
  s.boxMax = r.vec3("box.max", {}, true);
  for (int a = 0; a < 3; ++a)
    if (!(s.boxMax[a] > s.boxMin[a]))
      fail(origin, "box.max must exceed box.min on every axis, axis " + std::to_string(a) + " has min " +
                       std::to_string(s.boxMin[a]) + " and max " + std::to_string(s.boxMax[a]));

  const toml::node* fluid = r.find("fluid");
  const toml::array* blocks = fluid ? fluid->as_array() : nullptr;
  if (!blocks || blocks->empty()) fail(origin, "at least one [[fluid]] block is required");
  for (std::size_t b = 0; b < blocks->size(); ++b) {
    const std::string p = "fluid[" + std::to_string(b) + "]";
    if (!(*blocks)[b].is_table()) fail(origin, p + " must be a table");
    FluidBlock fb;
    fb.min = r.vec3(p + ".min", {}, true);
    fb.max = r.vec3(p + ".max", {}, true);
    fb.velocity = r.vec3(p + ".velocity", {0, 0, 0});
    for (int a = 0; a < 3; ++a) {
      if (!(fb.max[a] > fb.min[a]))
        fail(origin, p + ".max must exceed " + p + ".min on axis " + std::to_string(a));
      if (fb.min[a] < s.boxMin[a] || fb.max[a] > s.boxMax[a]) {
        std::ostringstream os;
        os << p << " lies outside the box on axis " << a << ": [" << fb.min[a] << ", " << fb.max[a]
           << "] is not inside [" << s.boxMin[a] << ", " << s.boxMax[a] << "]";
        fail(origin, os.str());
      }
    }
    s.fluid.push_back(fb);
  }

  s.spacing = r.number("physics.spacing", 0);
  positive(origin, "physics.spacing", s.spacing);
  s.h = r.number("physics.h", 2.0 * s.spacing);
  positive(origin, "physics.h", s.h);
  s.restDensity = r.number("physics.rest_density", s.restDensity);
  positive(origin, "physics.rest_density", s.restDensity);
  s.soundSpeed = r.number("physics.sound_speed", 0);
  positive(origin, "physics.sound_speed", s.soundSpeed, true);
  s.stiffness = r.number("physics.stiffness", 0);
  positive(origin, "physics.stiffness", s.stiffness, true);
  s.viscosity = r.number("physics.viscosity", 0);
  positive(origin, "physics.viscosity", s.viscosity, true);
  s.mass = r.number("physics.mass", 0);
  positive(origin, "physics.mass", s.mass, true);
  s.gravity = r.vec3("physics.gravity", s.gravity);
  s.wallDamping = r.number("physics.wall_damping", s.wallDamping);
  if (s.wallDamping < 0 || s.wallDamping > 1)
    fail(origin, "physics.wall_damping must be in [0, 1], got " + std::to_string(s.wallDamping));
  s.dt = r.number("physics.dt", 0);
  positive(origin, "physics.dt", s.dt, true);
  s.clampNegativePressure = r.boolean("physics.clamp_negative_pressure", s.clampNegativePressure);

  s.stencil.rx = static_cast<int>(r.integer("stencil.rx", s.stencil.rx));
  s.stencil.ry = static_cast<int>(r.integer("stencil.ry", s.stencil.ry));
  s.stencil.rz = static_cast<int>(r.integer("stencil.rz", s.stencil.rz));
  s.stencil.ellipsoid = r.boolean("stencil.ellipsoid", s.stencil.ellipsoid);
  for (auto [k, v] : {std::pair{"stencil.rx", s.stencil.rx}, {"stencil.ry", s.stencil.ry}, {"stencil.rz", s.stencil.rz}})
    if (v < 1 || v > 16) fail(origin, std::string(k) + " must be in [1, 16], got " + std::to_string(v));

  s.relayoutCheckEvery = static_cast<int>(r.integer("grid.relayout_check_every", s.relayoutCheckEvery));
  if (s.relayoutCheckEvery < 0) fail(origin, "grid.relayout_check_every must be >= 0 (0 = never), got " + std::to_string(s.relayoutCheckEvery));
  s.relayoutTolerance = r.number("grid.relayout_tolerance", s.relayoutTolerance);
  positive(origin, "grid.relayout_tolerance", s.relayoutTolerance);
  s.recallThreshold = r.number("grid.recall_threshold", s.recallThreshold);
  if (s.recallThreshold < 0 || s.recallThreshold > 1)
    fail(origin, "grid.recall_threshold must be in [0, 1], got " + std::to_string(s.recallThreshold));
  s.recallSamples = static_cast<int>(r.integer("grid.recall_samples", s.recallSamples));
  if (s.recallSamples < 1) fail(origin, "grid.recall_samples must be >= 1, got " + std::to_string(s.recallSamples));

  s.endTime = r.number("run.end_time", s.endTime);
  positive(origin, "run.end_time", s.endTime);
  s.steps = r.integer("run.steps", s.steps);
  if (s.steps < 0) fail(origin, "run.steps must be >= 0, got " + std::to_string(s.steps));
  s.outputInterval = r.number("run.output_interval", s.outputInterval);
  positive(origin, "run.output_interval", s.outputInterval, true);
  s.checkEvery = static_cast<int>(r.integer("run.check_every", s.checkEvery));
  if (s.checkEvery < 1) fail(origin, "run.check_every must be >= 1, got " + std::to_string(s.checkEvery));
  s.neighbors = r.string("run.neighbors", s.neighbors, {"ngrid", "uniform"});
  s.format = r.string("output.format", s.format, {"vtk", "hdf5", "none"});
  s.checkpointInterval = r.number("run.checkpoint_interval", s.checkpointInterval);
  positive(origin, "run.checkpoint_interval", s.checkpointInterval, true);

  r.rejectUnknown(root, "");

  std::ostringstream os;
  os << root;
  s.sourceText = os.str();
  (void)derivePhysics(s);  // validates dt against its bound
  return s;
}

Scene loadSceneFile(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("scene " + path + ": cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parseScene(ss.str(), path, overrides);
}

Scene defaultScene(const std::vector<std::string>& overrides) {
  return parseScene(defaultSceneText(), "<default dam break>", overrides);
}

DerivedPhysics derivePhysics(const Scene& s) {
  DerivedPhysics d{};
  d.h = s.h;
  double top = s.boxMin[2];
  for (const auto& b : s.fluid) top = std::max(top, b.max[2]);
  d.fluidHeight = top - s.boxMin[2];
  const double g = std::sqrt(s.gravity[0] * s.gravity[0] + s.gravity[1] * s.gravity[1] + s.gravity[2] * s.gravity[2]);
  // The sound speed: given, or that of a given stiffness (k = c0^2), or 10 sqrt(2 g H).
  d.c0 = s.soundSpeed > 0   ? s.soundSpeed
         : s.stiffness > 0 ? std::sqrt(s.stiffness)
                           : 10.0 * std::sqrt(2.0 * g * d.fluidHeight);
  if (!(d.c0 > 0))
    throw std::runtime_error("scene: the sound speed derives from gravity and fluid height and is 0; "
                             "set physics.sound_speed");
  d.stiffness = s.stiffness > 0 ? s.stiffness : d.c0 * d.c0;
  d.viscosity = s.viscosity > 0 ? s.viscosity : 5e-4 * s.restDensity * d.h * d.c0;
  if (s.mass > 0) {
    d.mass = s.mass;
  } else {
    // The mass that gives an interior lattice particle exactly the rest density.
    const double h2 = d.h * d.h;
    const int n = static_cast<int>(std::ceil(d.h / s.spacing));
    double sum = 0;
    for (int i = -n; i <= n; ++i)
      for (int j = -n; j <= n; ++j)
        for (int k = -n; k <= n; ++k) {
          const double r2 = s.spacing * s.spacing * (i * i + j * j + k * k);
          if (r2 < h2) sum += std::pow(h2 - r2, 3);
        }
    const double poly6 = 315.0 / (64.0 * M_PI * std::pow(d.h, 9));
    d.mass = s.restDensity / (poly6 * sum);
  }
  d.dtMax = 0.25 * d.h / d.c0;
  d.dt = s.dt > 0 ? s.dt : 0.2 * d.h / d.c0;
  if (d.dt > d.dtMax) {
    std::ostringstream os;
    os << "scene: physics.dt = " << d.dt << " s exceeds the stability bound 0.25 h / c0 = " << d.dtMax
       << " s (h = " << d.h << " m, c0 = " << d.c0 << " m/s)";
    throw std::runtime_error(os.str());
  }
  return d;
}

}  // namespace ngrid
