#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <set>
#include <string>
#include <string_view>

#include "engine/error.hpp"
#include "engine/mesh_gen/generate.hpp"
#include "engine/scene/load_generator.hpp"
#include "engine/mesh_gen/surface_mesh_cache.hpp"
#include "engine/scene/material_presets.hpp"
#include "engine/scene/scene_def.hpp"

namespace tendril {

namespace {

namespace fs = std::filesystem;

// A YAML node together with the dotted field path that reached it, for messages.
// A value echoed back in a message: at most 80 characters, the rest elided.
std::string echo(const std::string& v) { return v.size() <= 80 ? v : v.substr(0, 80) + "... (" + std::to_string(v.size()) + " characters)"; }

// Why `path` cannot be read as a file, or "" when it is a regular file. Never throws: the throwing
// std::filesystem calls abort a parse on a name the system refuses (ENAMETOOLONG, found by fuzzing).
std::string file_problem(const std::string& path, const char* what) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory) return std::string(what) + " cannot be read (" + ec.message() + "): " + echo(path);
  if (ec || !fs::exists(st)) return std::string(what) + " not found: " + path;
  if (fs::is_directory(st)) return "not a regular file: " + path + " is a directory";
  if (!fs::is_regular_file(st)) return "not a regular file: " + path + " (a FIFO or a device?)";
  return "";
}


bool valid_utf8(const std::string& s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = s[i];
    const int n = c < 0x80 ? 0 : (c >> 5) == 6 ? 1 : (c >> 4) == 14 ? 2 : (c >> 3) == 30 ? 3 : -1;
    if (n < 0 || i + n >= s.size()) return false;
    for (int k = 1; k <= n; ++k)
      if (i + k >= s.size() || (static_cast<unsigned char>(s[i + k]) >> 6) != 2) return false;
    i += n + 1;
  }
  return true;
}

struct Field {
  const std::string* file;
  YAML::Node node;
  std::string path;

  std::string where() const {
    const int line = node.Mark().line;
    std::string w = *file;
    if (line >= 0) (w += ':') += std::to_string(line + 1);
    return w + ": " + path;
  }
  [[noreturn]] void fail(const std::string& what) const { throw InputError(where() + ": " + what); }
  bool has(const char* key) const { return node.IsMap() && node[key].IsDefined() && !node[key].IsNull(); }
  Field operator[](const char* key) const { return {file, node[key], path.empty() ? key : path + "." + key}; }
  Field at(std::size_t i) const { return {file, node[i], path + "[" + std::to_string(i) + "]"}; }

  void only_keys(std::initializer_list<const char*> allowed) const {
    if (!node.IsMap()) fail("expected a mapping of keys");
    std::set<std::string> ok(allowed.begin(), allowed.end());
    for (const auto& kv : node) {
      // a list or mapping as a key (`? [a, b]`) has no text: as<std::string> would throw
      if (!kv.first.IsScalar() && !kv.first.IsNull())
        Field{file, kv.first, path}.fail("a key must be a name, not a list or a mapping");
      const std::string k = kv.first.as<std::string>();
      if (!ok.count(k)) {
        Field f{file, kv.first, path.empty() ? k : path + "." + k};
        f.fail("unknown key (see docs/scene-format.md)");
      }
    }
  }

  double number() const {
    if (!node.IsScalar()) fail("expected a number");
    double v;
    try {
      v = node.as<double>();
    } catch (const YAML::Exception&) {
      fail("expected a number, got '" + echo(node.Scalar()) + "'");
    }
    if (!std::isfinite(v)) fail("must be a finite number, got '" + echo(node.Scalar()) + "'");
    return v;
  }
  int integer() const {
    if (!node.IsScalar()) fail("expected an integer");
    try {
      return node.as<int>();
    } catch (const YAML::Exception&) {
      fail("expected an integer, got '" + echo(node.Scalar()) + "'");
    }
  }
  std::string text() const {
    if (!node.IsScalar()) fail("expected a string");
    return node.Scalar();
  }
  bool boolean() const {
    try {
      return node.as<bool>();
    } catch (const YAML::Exception&) {
      fail("expected true or false");
    }
  }
  template <std::size_t N>
  std::array<double, N> numbers() const {
    if (!node.IsSequence() || node.size() != N) fail("expected a list of " + std::to_string(N) + " numbers");
    std::array<double, N> out;
    for (std::size_t i = 0; i < N; ++i) out[i] = at(i).number();
    return out;
  }
  std::string choice(std::initializer_list<const char*> options) const {
    const std::string v = text();
    for (const char* o : options)
      if (v == o) return v;
    std::string list;
    for (const char* o : options) list += std::string(list.empty() ? "" : ", ") + o;
    fail("'" + echo(v) + "' is not one of: " + list);
  }
  double positive() const {
    const double v = number();
    if (!(v > 0)) fail("must be positive, got " + echo(node.Scalar()));
    return v;
  }
};

// `mesh: {surface: FILE.stl | [FILES], size: H, inclusions, featureAngle, refine: [...]}`: the
// surfaces and the mesher's options, meshed (or read back from the cache) when the Model is built.
void mesh_from_surface(const Field& m, const std::string& base_dir, SurfaceMeshDef& def) {
  m.only_keys({"surface", "size", "inclusions", "featureAngle", "refine"});
  std::vector<std::string> files;
  auto add_file = [&](const Field& f) {
    const fs::path p = f.text();
    const std::string path = (p.is_absolute() ? p : fs::path(base_dir) / p).lexically_normal().string();
    if (const std::string why = file_problem(path, "surface file"); !why.empty()) f.fail(why);
    files.push_back(path);
  };
  const Field sf = m["surface"];
  if (sf.node.IsSequence()) {
    if (sf.node.size() == 0) sf.fail("expected an STL file or a list of them");
    for (std::size_t i = 0; i < sf.node.size(); ++i) add_file(sf.at(i));
  } else {
    add_file(sf);
  }
  if (!m.has("size")) m.fail("size (the target element edge length) is required with surface:");
  SurfaceMeshOptions o;
  o.size = m["size"].positive();
  if (m.has("inclusions")) o.inner_as_inclusion = m["inclusions"].boolean();
  if (m.has("featureAngle")) {
    o.feature_angle_deg = m["featureAngle"].positive();
    if (o.feature_angle_deg > 180) m["featureAngle"].fail("must lie in (0, 180] degrees");
  }
  if (m.has("refine")) {
    const Field r = m["refine"];
    if (!r.node.IsSequence()) r.fail("expected a list of {center, radius, size} or {box, size}");
    for (std::size_t i = 0; i < r.node.size(); ++i) {
      const Field e = r.at(i);
      e.only_keys({"center", "radius", "box", "size"});
      MeshRefinement ref;
      if (!e.has("size")) e.fail("size (the element size inside) is required");
      ref.size = e["size"].positive();
      if (e.has("box") == e.has("center")) e.fail("give either box: [x0, y0, z0, x1, y1, z1] or center: and radius:");
      if (e.has("box")) {
        ref.kind = MeshRefinement::Kind::Box;
        const auto b = e["box"].numbers<6>();
        for (int a = 0; a < 3; ++a)
          if (!(b[a] < b[a + 3])) e["box"].fail("min not below max on axis " + std::string(1, "xyz"[a]));
        std::copy(b.begin(), b.end(), ref.geometry.begin());
      } else {
        if (!e.has("radius")) e.fail("radius is required with center:");
        const auto c = e["center"].numbers<3>();
        ref.geometry = {c[0], c[1], c[2], e["radius"].positive(), 0, 0};
      }
      o.refine.push_back(ref);
    }
  }
  def.files = files;
  def.options = o;
  def.where = m.where();
  def.cache_dir = surface_mesh_cache_dir(base_dir);
}

Selector parse_selector(const Field& f, bool allow_nodes) {
  Selector s;
  s.where = f.where();
  int given = 0;
  if (f.has("box")) {
    ++given;
    s.kind = Selector::Kind::Box;
    s.box = f["box"].numbers<6>();
    for (int a = 0; a < 3; ++a)
      if (s.box[a] > s.box[a + 3]) f["box"].fail("min above max on axis " + std::string(1, "xyz"[a]));
  }
  if (f.has("sphere")) {
    ++given;
    s.kind = Selector::Kind::Sphere;
    const Field sp = f["sphere"];
    sp.only_keys({"center", "radius"});
    s.center = sp["center"].numbers<3>();
    s.radius = sp["radius"].positive();
  }
  if (f.has("nodes")) {
    ++given;
    if (!allow_nodes) f["nodes"].fail("elements are chosen by box, sphere or region, not by nodes");
    s.kind = Selector::Kind::Nodes;
    const Field n = f["nodes"];
    if (!n.node.IsSequence() || n.node.size() == 0) n.fail("expected a non-empty list of node indices");
    for (std::size_t i = 0; i < n.node.size(); ++i) s.nodes.push_back(n.at(i).integer());
  }
  if (f.has("region")) {
    ++given;
    s.kind = Selector::Kind::Region;
    s.region = f["region"].integer();
  }
  if (given != 1) f.fail("give exactly one of box, sphere, nodes or region");
  return s;
}

// The keys of a hyperelastic material (besides `model`), in the ABAQUS names, SOFA's, and the
// small-strain equivalents.
#define TENDRIL_HYPER_KEYS                                                                                         \
  "model", "C10", "C01", "C20", "C30", "D1", "D2", "D3", "mu1", "mu2", "mu3", "alpha1", "alpha2", "alpha3",       \
      "shearModulus", "bulkModulus", "materialName", "ParameterSet", "preset"

bool has_hyper_keys(const Field& f) {
  for (const char* k : {"model", "C10", "C01", "C20", "C30", "D1", "D2", "D3", "mu1", "mu2", "mu3", "alpha1",
                        "alpha2", "alpha3", "shearModulus", "bulkModulus", "materialName", "ParameterSet", "preset"})
    if (f.has(k)) return true;
  return false;
}

// A hyperelastic law from `model:` (ABAQUS forms) or SOFA's `materialName:`/`ParameterSet:`; nullopt
// for the linear material (no such key, or model: linear). Fails on a key that does not belong to
// the model, on parameters unstable at small strain (C10 + C01 <= 0, sum mu_i <= 0, Di <= 0), and
// on a missing volumetric term (linear tetrahedra cannot model an incompressible material).
// units: the scene's `units` when given (null: not given), which a preset needs to convert its SI values.
std::optional<kernels::HyperLaw> parse_hyper(const Field& f, const std::string* units) {
  if (!has_hyper_keys(f)) return std::nullopt;
  kernels::HyperLaw law;
  auto reject = [&](std::initializer_list<const char*> keys, const std::string& model) {
    for (const char* k : keys)
      if (f.has(k)) f[k].fail("not a parameter of " + model);
  };
  if (f.has("preset")) {
    const std::string name = f["preset"].text();
    const MaterialPreset* p = find_material_preset(name);
    if (!p) {
      std::string list;
      for (const MaterialPreset& q : material_presets()) list += (list.empty() ? "" : ", ") + q.name;
      f["preset"].fail("no preset '" + echo(name) + "' (presets: " + list + ")");
    }
    reject({"model", "materialName", "ParameterSet", "C10", "C01", "C20", "C30", "D2", "D3", "mu1", "mu2", "mu3",
            "alpha1", "alpha2", "alpha3", "shearModulus", "youngModulus"},
           "a preset (it sets the model and its coefficients; give D1, bulkModulus or poissonRatio)");
    // presets are stored in SI (Pa); the scene's units say what its stresses are in
    if (!units || (*units != "SI" && *units != "mm-kg-s"))
      f["preset"].fail("a preset needs the scene's units: SI or mm-kg-s (the preset is stored in Pa)" +
                       std::string(units ? ", got '" + echo(*units) + "'" : ", and the scene has no units key"));
    const double to_scene = *units == "SI" ? 1.0 : 1e-3;  // 1 kg/(mm s^2) = 1000 Pa
    law = p->law;
    law.c10 *= to_scene, law.c20 *= to_scene, law.c30 *= to_scene, law.c01 *= to_scene;
    const int given = f.has("D1") + f.has("bulkModulus") + f.has("poissonRatio");
    if (given != 1)
      f.fail("preset '" + name + "' is an incompressible fit: give one of D1, bulkModulus or poissonRatio (linear "
             "tetrahedra need a compressible material; 0.45 to 0.49 is the usual compromise, they lock near 0.5)");
    if (f.has("D1")) law.inv_d[0] = 1.0 / f["D1"].positive();
    if (f.has("bulkModulus")) law.inv_d[0] = f["bulkModulus"].positive() / 2;
    if (f.has("poissonRatio")) {
      const double nu = f["poissonRatio"].number();
      if (!(nu > -1 && nu < 0.5)) f["poissonRatio"].fail("must lie in (-1, 0.5)");
      const double mu = law.shear_modulus();
      law.inv_d[0] = mu * (1 + nu) / (3 * (1 - 2 * nu));  // K / 2 with K = 2 mu (1 + nu) / (3 (1 - 2 nu))
    }
    return law;
  }
  if (f.has("materialName")) {
    if (f.has("model")) f["materialName"].fail("give model (ABAQUS forms) or materialName (SOFA's forms), not both");
    const std::string name = f["materialName"].choice({"NeoHookean"});
    reject({"C10", "C01", "C20", "C30", "D1", "D2", "D3", "mu1", "mu2", "mu3", "alpha1", "alpha2", "alpha3",
            "shearModulus", "bulkModulus", "youngModulus", "poissonRatio"},
           "SOFA's " + name + " (its ParameterSet gives \"mu lambda\")");
    if (!f.has("ParameterSet")) f.fail("materialName: NeoHookean needs ParameterSet: \"mu lambda\"");
    const Field ps = f["ParameterSet"];
    std::vector<double> v;
    if (ps.node.IsSequence()) {
      for (std::size_t i = 0; i < ps.node.size(); ++i) v.push_back(ps.at(i).number());
    } else {
      std::istringstream in(ps.text());
      std::string tok;
      while (in >> tok) {
        char* end = nullptr;
        const double x = std::strtod(tok.c_str(), &end);
        if (end == tok.c_str() || *end != 0 || !std::isfinite(x)) ps.fail("expected numbers, got '" + echo(tok) + "'");
        v.push_back(x);
      }
    }
    if (v.size() != 2) ps.fail("NeoHookean takes two parameters \"mu lambda\", got " + std::to_string(v.size()));
    if (!(v[0] > 0)) ps.fail("mu must be positive");
    if (!(v[1] + 2.0 / 3.0 * v[0] > 0)) ps.fail("lambda + 2 mu / 3 (the bulk modulus) must be positive");
    law.sofa_mu = v[0];
    law.sofa_lambda = v[1];
    return law;
  }
  if (f.has("ParameterSet")) f["ParameterSet"].fail("ParameterSet goes with materialName (SOFA's forms)");
  const std::string model =
      f.has("model") ? f["model"].choice({"linear", "neoHookean", "mooneyRivlin", "yeoh", "ogden"}) : "";
  if (model.empty()) f.fail("hyperelastic parameters need model: neoHookean | mooneyRivlin | yeoh | ogden");
  if (model == "linear") {
    reject({"C10", "C01", "C20", "C30", "D1", "D2", "D3", "mu1", "mu2", "mu3", "alpha1", "alpha2", "alpha3",
            "shearModulus", "bulkModulus"},
           "the linear material (youngModulus, poissonRatio)");
    return std::nullopt;
  }
  auto positive_d = [&](const char* key, int i) {
    if (f.has(key)) law.inv_d[i] = 1.0 / f[key].positive();
  };
  // the volumetric part: D1 (or bulkModulus K = 2 / D1); D2, D3 for Yeoh and Ogden
  auto volumetric = [&](bool higher) {
    if (!higher) reject({"D2", "D3"}, model + " (D2 and D3 belong to yeoh and ogden)");
    if (f.has("D1") && f.has("bulkModulus")) f.fail("give D1 or bulkModulus (K = 2 / D1), not both");
    positive_d("D1", 0);
    if (f.has("bulkModulus")) law.inv_d[0] = f["bulkModulus"].positive() / 2;
    positive_d("D2", 1);
    positive_d("D3", 2);
    if (law.inv_d[0] == 0)
      f.fail("give D1 or bulkModulus: without a volumetric term the material is incompressible, which linear "
             "tetrahedra cannot model (they lock; there are no hybrid elements)");
  };
  if (model == "neoHookean") {
    reject({"C01", "C20", "C30", "mu1", "mu2", "mu3", "alpha1", "alpha2", "alpha3"}, "neoHookean (C10, D1)");
    const int given = f.has("C10") + f.has("shearModulus") + (f.has("youngModulus") || f.has("poissonRatio"));
    if (given != 1) f.fail("neoHookean takes one of: C10 with D1, shearModulus with bulkModulus, youngModulus with poissonRatio");
    if (f.has("C10")) {
      law.c10 = f["C10"].positive();
      volumetric(false);
    } else if (f.has("shearModulus")) {
      law.c10 = f["shearModulus"].positive() / 2;
      if (f.has("D1")) f["D1"].fail("give bulkModulus with shearModulus (or C10 with D1)");
      volumetric(false);
    } else {
      if (!f.has("youngModulus") || !f.has("poissonRatio")) f.fail("give youngModulus and poissonRatio together");
      if (f.has("D1") || f.has("bulkModulus")) f.fail("youngModulus and poissonRatio already set the bulk modulus");
      const double e = f["youngModulus"].positive(), nu = f["poissonRatio"].number();
      if (!(nu > -1 && nu < 0.5)) f["poissonRatio"].fail("must lie in (-1, 0.5)");
      law.c10 = e / (4 * (1 + nu));
      law.inv_d[0] = e / (6 * (1 - 2 * nu));
    }
    return law;
  }
  reject({"shearModulus", "youngModulus", "poissonRatio"}, model + " (give its coefficients; bulkModulus may replace D1)");
  if (model == "mooneyRivlin") {
    reject({"C20", "C30", "mu1", "mu2", "mu3", "alpha1", "alpha2", "alpha3"}, "mooneyRivlin (C10, C01, D1)");
    if (!f.has("C10") || !f.has("C01")) f.fail("mooneyRivlin needs C10 and C01");
    law.c10 = f["C10"].number();
    law.c01 = f["C01"].number();
    if (!(law.c10 + law.c01 > 0))
      f.fail("C10 + C01 must be positive (the small-strain shear modulus 2 (C10 + C01)): the material is unstable");
    volumetric(false);
  } else if (model == "yeoh") {
    reject({"C01", "mu1", "mu2", "mu3", "alpha1", "alpha2", "alpha3"}, "yeoh (C10, C20, C30, D1, D2, D3)");
    if (!f.has("C10")) f.fail("yeoh needs C10");
    law.c10 = f["C10"].number();
    if (!(law.c10 > 0)) f["C10"].fail("must be positive (the small-strain shear modulus is 2 C10): the material is unstable");
    if (f.has("C20")) law.c20 = f["C20"].number();
    if (f.has("C30")) law.c30 = f["C30"].number();
    volumetric(true);
  } else {
    reject({"C10", "C01", "C20", "C30"}, "ogden (mu1..mu3, alpha1..alpha3, D1..D3)");
    const char* mus[3] = {"mu1", "mu2", "mu3"};
    const char* als[3] = {"alpha1", "alpha2", "alpha3"};
    double sum = 0;
    for (int p = 0; p < 3; ++p) {
      if (f.has(mus[p]) != f.has(als[p])) f.fail(std::string(mus[p]) + " and " + als[p] + " go together");
      if (!f.has(mus[p])) continue;
      if (p > 0 && law.n_ogden != p) f[mus[p]].fail(std::string("give the terms in order: ") + mus[p - 1] + " is missing");
      const double mu = f[mus[p]].number(), al = f[als[p]].number();
      if (al == 0) f[als[p]].fail("must not be zero");
      law.ogden_mu[law.n_ogden] = mu;
      law.ogden_alpha[law.n_ogden++] = al;
      sum += mu;
    }
    if (law.n_ogden == 0) f.fail("ogden needs mu1 and alpha1");
    if (!(sum > 0))
      f.fail("the sum of the mu_i must be positive (the small-strain shear modulus): the material is unstable");
    volumetric(true);
  }
  return law;
}

void parse_material(const Field& f, MaterialDef& m, const std::string* units) {
  f.only_keys({"youngModulus", "poissonRatio", "massDensity", "totalMass", TENDRIL_HYPER_KEYS});
  m.where = f.where();
  m.hyper = parse_hyper(f, units);
  if (m.hyper) {
    m.model = f.has("materialName") ? "sofa:" + f["materialName"].text()
              : f.has("preset")     ? "preset:" + f["preset"].text()
                                    : f["model"].text();
    const double mu = m.hyper->shear_modulus(), k = m.hyper->bulk_modulus();
    m.young = 9 * k * mu / (3 * k + mu);
    m.poisson = (3 * k - 2 * mu) / (2 * (3 * k + mu));
  } else {
    if (!f.has("youngModulus")) f.fail("youngModulus is required");
    if (!f.has("poissonRatio")) f.fail("poissonRatio is required");
    m.young = f["youngModulus"].positive();
    m.poisson = f["poissonRatio"].number();
    if (!(m.poisson > -1 && m.poisson < 0.5))
      f["poissonRatio"].fail("must lie in (-1, 0.5): 0.5 is incompressible, which linear tetrahedra cannot model");
  }
  if (f.has("massDensity") && f.has("totalMass")) f.fail("give massDensity or totalMass, not both");
  if (f.has("massDensity")) m.mass_density = f["massDensity"].positive();
  if (f.has("totalMass")) m.total_mass = f["totalMass"].positive();
}

std::array<bool, 3> parse_axes(const Field& f) {
  if (!f.node.IsSequence() || f.node.size() == 0) f.fail("expected a list of axes among x, y, z");
  std::array<bool, 3> axes{false, false, false};
  for (std::size_t i = 0; i < f.node.size(); ++i) {
    const std::string a = f.at(i).choice({"x", "y", "z"});
    axes[a[0] - 'x'] = true;
  }
  return axes;
}

void parse_dynamic(const Field& f, DynamicOptions& d) {
  f.only_keys({"dt", "steps", "rayleighStiffness", "rayleighMass", "firstOrder", "scheme", "settleTolerance",
               "outputEvery", "inverse"});
  if (f.has("inverse")) d.inverse = f["inverse"].boolean();
  if (!f.has("dt")) f.fail("a dynamic task needs dt (the time step)");
  d.dt = f["dt"].number();
  if (!(d.dt > 0)) f["dt"].fail("must be positive (the time step)");
  if (!f.has("steps")) f.fail("a dynamic task needs steps (how many time steps to run)");
  d.steps = f["steps"].integer();
  if (d.steps < 1) f["steps"].fail("must be at least 1");
  auto non_negative = [&](const char* key, double& out) {
    if (!f.has(key)) return;
    out = f[key].number();
    if (out < 0) f[key].fail("must not be negative (Rayleigh damping coefficients are >= 0)");
  };
  non_negative("rayleighStiffness", d.rayleigh_stiffness);
  non_negative("rayleighMass", d.rayleigh_mass);
  if (f.has("firstOrder")) d.first_order = f["firstOrder"].boolean();
  if (f.has("scheme"))
    d.scheme = f["scheme"].choice({"semiImplicit", "backwardEuler"}) == "backwardEuler" ? DynamicScheme::BackwardEuler
                                                                                       : DynamicScheme::SemiImplicit;
  if (f.has("settleTolerance")) d.settle_tolerance = f["settleTolerance"].positive();
  if (f.has("outputEvery")) {
    d.output_every = f["outputEvery"].integer();
    if (d.output_every < 1) f["outputEvery"].fail("must be at least 1");
  }
}

void parse_solver(const Field& f, SolverOptions& s) {
  f.only_keys({"linear", "tolerance", "incrementTolerance", "maxIterations", "loadIncrements", "preconditioner",
               "pcgTolerance", "pcgMaxIterations", "factorization", "ordering", "cableStiffness", "refactorDrift",
               "refactorPcgTolerance", "newton", "tangent", "pseudoTransient", "anderson", "exactJacobian",
               "exactSolver", "trustRegion"});
  if (f.has("exactJacobian")) s.exact_jacobian = f["exactJacobian"].boolean();
  if (f.has("exactSolver"))
    s.exact_solver = f["exactSolver"].choice({"gmres", "lu"}) == "lu" ? ExactSolverKind::Lu : ExactSolverKind::Gmres;
  if (f.has("trustRegion")) s.trust_region = f["trustRegion"].boolean();
  if (f.has("pseudoTransient")) s.pseudo_transient = f["pseudoTransient"].boolean();
  if (f.has("anderson")) {
    s.anderson = f["anderson"].integer();
    if (s.anderson < 0 || s.anderson > 20) f["anderson"].fail("must be a whole number from 0 (off) to 20");
  }
  if (f.has("linear")) s.linear = f["linear"].choice({"cholmod", "pcg"}) == "pcg" ? LinearSolverKind::Pcg : LinearSolverKind::Cholmod;
  if (f.has("tolerance")) s.tolerance = f["tolerance"].positive();
  if (f.has("incrementTolerance")) s.increment_tolerance = f["incrementTolerance"].positive();
  if (f.has("maxIterations")) {
    s.max_iterations = f["maxIterations"].integer();
    if (s.max_iterations < 1) f["maxIterations"].fail("must be at least 1");
  }
  if (f.has("loadIncrements")) {
    s.load_increments = f["loadIncrements"].integer();
    if (s.load_increments < 1) f["loadIncrements"].fail("must be at least 1");
  }
  if (f.has("preconditioner"))
    s.preconditioner = f["preconditioner"].choice({"jacobi", "cholesky"}) == "cholesky"
                           ? PcgPreconditionerKind::StaleCholesky
                           : PcgPreconditionerKind::Jacobi;
  if (f.has("pcgTolerance")) s.pcg_tolerance = f["pcgTolerance"].positive();
  if (f.has("pcgMaxIterations")) {
    s.pcg_max_iterations = f["pcgMaxIterations"].integer();
    if (s.pcg_max_iterations < 1) f["pcgMaxIterations"].fail("must be at least 1");
  }
  if (f.has("factorization"))
    s.cholesky.kind = solvers::parse_factor_kind(f["factorization"].choice({"auto", "native", "supernodal", "simplicial"}));
  if (f.has("ordering")) s.cholesky.ordering = solvers::parse_ordering(f["ordering"].choice({"auto", "amd", "metis", "natural"}));
  if (f.has("cableStiffness")) s.cable_stiffness = f["cableStiffness"].boolean();
  if (f.has("tangent")) s.consistent_tangent = f["tangent"].choice({"elastic", "consistent"}) == "consistent";
  if (f.has("refactorDrift")) {
    s.refactor_drift = f["refactorDrift"].number();
    if (!(s.refactor_drift >= 0 && s.refactor_drift < 3.2))
      f["refactorDrift"].fail("must be an angle in radians between 0 and pi (0: refactor every step)");
  }
  if (f.has("refactorPcgTolerance")) s.refactor_pcg_tolerance = f["refactorPcgTolerance"].positive();
  if (f.has("newton")) s.newton = f["newton"].choice({"full", "modified"}) == "modified" ? NewtonKind::Modified : NewtonKind::Full;
}

std::vector<std::array<double, 3>> point_list(const Field& f) {
  if (!f.node.IsSequence() || f.node.size() == 0) f.fail("expected a non-empty list of [x, y, z] points");
  std::vector<std::array<double, 3>> out;
  for (std::size_t i = 0; i < f.node.size(); ++i) out.push_back(f.at(i).numbers<3>());
  return out;
}

// A name goes into CSV headers (name.lambda, ...), the trajectory's `limits` field and messages:
// valid UTF-8, not empty, none of , " ; : or control characters.
std::string constraint_name(const Field& f, const char* kind, std::size_t i) {
  if (!f.has("name")) return std::string(kind) + std::to_string(i);
  const std::string n = f["name"].text();
  if (n.empty()) f["name"].fail("must not be empty");
  if (n.size() > 200) f["name"].fail("is longer than 200 characters");
  for (unsigned char c : n)
    if (c < 0x20 || c == 0x7f || c == ',' || c == '"' || c == ';' || c == ':')
      f["name"].fail("'" + echo(n) + "' contains a character that CSV headers and limit lists reserve (, \" ; : or a "
                     "control character)");
  if (!valid_utf8(n)) f["name"].fail("is not valid UTF-8");
  return n;
}

// constraint_name for an entry of a list whose names must differ (bodies, obstacles): the name,
// after refusing one that an earlier entry already has.
template <class Entry>
std::string unique_name(const Field& f, const char* kind, std::size_t i, const std::vector<Entry>& earlier) {
  std::string n = constraint_name(f, kind, i);
  for (const Entry& o : earlier)
    if (o.name == n) f["name"].fail("a second " + std::string(kind) + " named '" + echo(n) + "'");
  return n;
}

void parse_effectors(const Field& list, SceneDef& s) {
  if (!list.node.IsSequence()) list.fail("expected a list of effectors");
  for (std::size_t i = 0; i < list.node.size(); ++i) {
    const Field f = list.at(i);
    f.only_keys({"name", "point", "effectorGoal", "useDirections", "trajectory", "payload"});
    EffectorDef e;
    e.name = constraint_name(f, "effector", i);
    e.where = f.where() + " (effector '" + e.name + "')";
    if (!f.has("point")) f.fail("point is required");
    e.point = f["point"].numbers<3>();
    e.goal = f.has("effectorGoal") ? f["effectorGoal"].numbers<3>() : e.point;
    if (f.has("trajectory")) e.trajectory = point_list(f["trajectory"]);
    if (f.has("useDirections")) {
      const auto d = f["useDirections"].numbers<3>();
      for (int a = 0; a < 3; ++a) {
        if (d[a] != 0 && d[a] != 1) f["useDirections"].fail("entries are 0 or 1");
        e.use[a] = d[a] != 0;
      }
    }
    if (f.has("payload")) e.payload = f["payload"].numbers<3>();
    s.effectors.push_back(e);
  }
}

void parse_actuators(const Field& list, SceneDef& s, bool has_sweep) {
  if (!list.node.IsSequence()) list.fail("expected a list of actuators");
  for (std::size_t i = 0; i < list.node.size(); ++i) {
    const Field f = list.at(i);
    if (!f.has("type")) f.fail("type is required (cable or cavity)");
    ActuatorDef a;
    a.type = f["type"].choice({"cable", "cavity"}) == "cable" ? ActuatorType::Cable : ActuatorType::Cavity;
    a.name = constraint_name(f, "actuator", i);
    a.where = f.where() + " (actuator '" + a.name + "')";
    auto fail = [&](const Field& g, const std::string& what) { throw InputError(g.where() + " (actuator '" + a.name + "'): " + what); };
    if (a.type == ActuatorType::Cable) {
      f.only_keys({"name", "type", "pullPoint", "hasPullPoint", "points", "minForce", "maxForce", "maxPositiveDisp",
                   "maxNegativeDisp", "maxDispVariation", "valueType", "value", "trajectory"});
      if (!f.has("points")) f.fail("points (the guides and the attachment) are required");
      a.points = point_list(f["points"]);
      if (f.has("hasPullPoint")) a.has_pull_point = f["hasPullPoint"].boolean();
      if (a.has_pull_point) {
        if (!f.has("pullPoint")) f.fail("pullPoint is required unless hasPullPoint: false");
        a.pull_point = f["pullPoint"].numbers<3>();
      } else if (a.points.size() < 2) {
        f["points"].fail("a cable without a pull point needs at least two points");
      }
      if (f.has("minForce")) a.min_force = f["minForce"].number();
      if (f.has("maxForce")) a.max_force = f["maxForce"].number();
      if (f.has("maxPositiveDisp")) a.max_delta = f["maxPositiveDisp"].number();
      if (f.has("maxNegativeDisp")) {
        const double v = f["maxNegativeDisp"].number();
        if (v < 0) fail(f["maxNegativeDisp"], "is a magnitude (delta >= -value) and must not be negative");
        a.min_delta = -v;
      }
      if (f.has("maxDispVariation")) a.max_delta_variation = f["maxDispVariation"].positive();
      if (f.has("valueType"))
        a.value_type = f["valueType"].choice({"force", "displacement"}) == "force" ? ValueType::Force : ValueType::Displacement;
    } else {
      f.only_keys({"name", "type", "surface", "surfaceRegion", "body", "flipNormal", "minPressure", "maxPressure",
                   "maxVolumeGrowth", "minVolumeGrowth", "maxPressureVariation", "maxVolumeGrowthVariation",
                   "valueType", "value", "trajectory"});
      if (f.has("surface") == f.has("surfaceRegion"))
        f.fail("give exactly one of surface (a closed triangle surface file) and surfaceRegion (a physical "
               "surface group of the mesh: its tag or name)");
      if (f.has("surface")) {
        const fs::path surf = f["surface"].text();
        a.surface_path = (surf.is_absolute() ? surf : fs::path(s.base_dir) / surf).lexically_normal().string();
        if (const std::string why = file_problem(a.surface_path, "surface file"); !why.empty()) fail(f["surface"], why);
        if (!s.bodies.empty()) {  // the surface file is in its body's mesh frame
          if (!f.has("body")) fail(f, "with several bodies, a cavity's surface file needs body: NAME (its transform places it)");
          const std::string name = f["body"].text();
          for (std::size_t b = 0; b < s.bodies.size(); ++b)
            if (s.bodies[b].name == name) a.body = int(b), a.body_transform = s.bodies[b].transform;
          if (a.body < 0) fail(f["body"], "no body named '" + echo(name) + "'");
        } else if (f.has("body")) {
          fail(f["body"], "body applies to scenes with several bodies");
        }
      } else {
        if (f.has("body")) fail(f["body"], "body applies to a cavity given by a surface file (surfaceRegion names the mesh's own group)");
        a.surface_region = f["surfaceRegion"].text();
        a.surface_region_where = f["surfaceRegion"].where() + " (actuator '" + a.name + "')";
        if (a.surface_region.empty()) fail(f["surfaceRegion"], "expected a physical group tag or name");
      }
      if (f.has("flipNormal")) a.flip_normal = f["flipNormal"].boolean(), a.flip_normal_given = true;
      if (f.has("minPressure")) a.min_force = f["minPressure"].number();
      if (f.has("maxPressure")) a.max_force = f["maxPressure"].number();
      if (f.has("minVolumeGrowth")) a.min_delta = f["minVolumeGrowth"].number();
      if (f.has("maxVolumeGrowth")) a.max_delta = f["maxVolumeGrowth"].number();
      if (f.has("maxPressureVariation")) a.max_force_variation = f["maxPressureVariation"].positive();
      if (f.has("maxVolumeGrowthVariation")) a.max_delta_variation = f["maxVolumeGrowthVariation"].positive();
      if (f.has("valueType"))
        a.value_type = f["valueType"].choice({"pressure", "volumeGrowth"}) == "pressure" ? ValueType::Force : ValueType::Displacement;
    }
    if (a.min_force > a.max_force) fail(f, "the force/pressure minimum is above its maximum");
    if (a.min_delta > a.max_delta) fail(f, "the displacement/volume-growth minimum is above its maximum");
    if (f.has("value")) {
      if (a.value_type == ValueType::Free) f["value"].fail("value needs a valueType");
      a.value = f["value"].number();
    }
    if (f.has("trajectory")) {
      if (a.value_type == ValueType::Free) f["trajectory"].fail("a trajectory needs a valueType");
      const Field t = f["trajectory"];
      if (!t.node.IsSequence() || t.node.size() == 0) t.fail("expected a non-empty list of values");
      for (std::size_t k = 0; k < t.node.size(); ++k) a.trajectory.push_back(t.at(k).number());
    }
    // a controlled actuator needs its value (a sweep sets the swept ones)
    if (a.value_type != ValueType::Free && !f.has("value") && !f.has("trajectory") && !has_sweep)
      f["valueType"].fail("needs a value (or a trajectory): without one nothing says what to impose");
    std::vector<double> values = a.trajectory;
    if (values.empty()) values.push_back(a.value);
    for (double v : values) {
      if (a.value_type == ValueType::Force && (v < a.min_force || v > a.max_force))
        fail(f, "the imposed force/pressure " + std::to_string(v) + " lies outside [min, max]");
      if (a.value_type == ValueType::Displacement && (v < a.min_delta || v > a.max_delta))
        fail(f, "the imposed displacement/volume growth " + std::to_string(v) + " lies outside its limits");
    }
    s.actuators.push_back(a);
  }
}

void parse_sensors(const Field& list, SceneDef& s) {
  if (!list.node.IsSequence()) list.fail("expected a list of sensors");
  for (std::size_t i = 0; i < list.node.size(); ++i) {
    const Field f = list.at(i);
    f.only_keys({"name", "type", "points", "targetLength", "trajectory"});
    if (f.has("type")) f["type"].choice({"length"});
    SensorDef d;
    d.name = constraint_name(f, "sensor", i);
    d.where = f.where() + " (sensor '" + d.name + "')";
    if (!f.has("points")) f.fail("points are required");
    d.points = point_list(f["points"]);
    if (d.points.size() < 2) f["points"].fail("a length sensor needs at least two points");
    if (f.has("targetLength")) d.target = f["targetLength"].positive();
    if (f.has("trajectory")) {
      const Field t = f["trajectory"];
      if (!t.node.IsSequence() || t.node.size() == 0) t.fail("expected a non-empty list of lengths");
      for (std::size_t k = 0; k < t.node.size(); ++k) d.trajectory.push_back(t.at(k).positive());
    }
    s.sensors.push_back(d);
  }
}

// `transform: {rotation, translation, scale}` (the scene's or a body's).
void parse_transform(const Field& t, TransformDef& out) {
  t.only_keys({"rotation", "translation", "scale"});
  if (t.has("rotation")) out.rotation_deg = t["rotation"].numbers<3>();
  if (t.has("translation")) out.translation = t["translation"].numbers<3>();
  if (t.has("scale")) out.scale = t["scale"].positive();
}

// `bodies: [{name, mesh, transform, material}]`: several bodies in one scene.
void parse_bodies(const Field& list, SceneDef& s, const std::string* units) {
  if (!list.node.IsSequence() || list.node.size() == 0) list.fail("expected a non-empty list of bodies");
  for (std::size_t i = 0; i < list.node.size(); ++i) {
    const Field f = list.at(i);
    f.only_keys({"name", "mesh", "transform", "material"});
    BodyDef b;
    b.name = unique_name(f, "body", i, s.bodies);  // it names CSV columns, as a constraint's does
    b.where = f.where() + " (body '" + b.name + "')";
    if (!f.has("mesh")) f.fail("mesh (the body's volume mesh file) is required");
    const fs::path mesh = f["mesh"].text();
    b.mesh_path = (mesh.is_absolute() ? mesh : fs::path(s.base_dir) / mesh).lexically_normal().string();
    if (const std::string why = file_problem(b.mesh_path, "mesh file"); !why.empty()) f["mesh"].fail(why);
    if (f.has("transform")) parse_transform(f["transform"], b.transform);
    if (f.has("material")) {
      MaterialDef m;
      parse_material(f["material"], m, units);
      if (m.mass_density || m.total_mass)
        f["material"].fail("a body's material sets its elastic law only; give massDensity or totalMass in the scene's "
                           "material (it applies to every body)");
      b.material = m;
    }
    s.bodies.push_back(b);
  }
  if (s.bodies.size() > 64) list.fail("at most 64 bodies");
}

// `obstacles: [{name, type: plane | sphere | box | cylinder, ...}]`: rigid obstacles in the placed
// frame, each with its shape's keys and an optional trajectory of translations.
void parse_obstacles(const Field& list, SceneDef& s) {
  if (!list.node.IsSequence()) list.fail("expected a list of obstacles");
  for (std::size_t i = 0; i < list.node.size(); ++i) {
    const Field f = list.at(i);
    f.only_keys({"name", "type", "point", "normal", "center", "size", "rotation", "radius", "axis", "height", "trajectory",
                 "friction", "file", "translation", "scale"});
    ObstacleDef d;
    d.name = unique_name(f, "obstacle", i, s.obstacles);  // it names CSV columns, as a constraint's does
    d.where = f.where() + " (obstacle '" + d.name + "')";
    if (!f.has("type")) f.fail("type is required: plane, sphere, box, cylinder or mesh");
    d.type = f["type"].choice({"plane", "sphere", "box", "cylinder", "mesh"});
    // the keys each shape takes (any other is refused, naming it)
    std::set<std::string> keys{"name", "type", "trajectory", "friction"};
    if (d.type == "plane") keys.insert({"point", "normal"});
    if (d.type == "sphere") keys.insert({"center", "radius"});
    if (d.type == "box") keys.insert({"center", "size", "rotation"});
    if (d.type == "cylinder") keys.insert({"center", "radius", "axis", "height"});
    if (d.type == "mesh") keys.insert({"file", "translation", "rotation", "scale"});
    for (const auto& kv : f.node) {
      const std::string k = kv.first.as<std::string>();
      if (!keys.count(k)) Field{f.file, kv.first, f.path + "." + k}.fail("not a key of a " + d.type + " obstacle");
    }
    auto need = [&](const char* key) {
      if (!f.has(key)) f.fail(std::string(key) + " is required for a " + d.type + " obstacle");
      return f[key];
    };
    auto unit = [&](const Field& v) {
      const auto a = v.numbers<3>();
      const double n = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
      if (!(n > 0)) v.fail("must not be the zero vector");
      return std::array<double, 3>{a[0] / n, a[1] / n, a[2] / n};
    };
    if (d.type == "plane") {
      d.point = need("point").numbers<3>();
      d.normal = unit(need("normal"));
    } else if (d.type == "mesh") {
      // a closed STL surface, placed as x = R(rotation) (scale v) + translation (read and checked
      // when the Model is built: engine/constraints/contact.cpp)
      const Field file = need("file");
      const fs::path p = file.text();
      d.file = (p.is_absolute() ? p : fs::path(s.base_dir) / p).lexically_normal().string();
      if (const std::string why = file_problem(d.file, "surface file"); !why.empty()) file.fail(why);
      d.file_where = file.where();
      if (f.has("translation")) d.point = f["translation"].numbers<3>();
      if (f.has("rotation")) d.rotation_deg = f["rotation"].numbers<3>();
      if (f.has("scale")) d.scale = f["scale"].positive();
    } else {
      d.point = need("center").numbers<3>();
    }
    if (d.type == "sphere" || d.type == "cylinder") d.radius = need("radius").positive();
    if (d.type == "box") {
      d.size = need("size").numbers<3>();
      for (int k = 0; k < 3; ++k)
        if (!(d.size[k] > 0)) f["size"].fail("every edge length must be positive");
      if (f.has("rotation")) d.rotation_deg = f["rotation"].numbers<3>();
    }
    if (d.type == "cylinder") {
      d.height = need("height").positive();
      if (f.has("axis")) d.axis = unit(f["axis"]);
    }
    if (f.has("trajectory")) {
      const Field t = f["trajectory"];
      if (!t.node.IsSequence() || t.node.size() == 0) t.fail("expected a non-empty list of translations [dx, dy, dz]");
      for (std::size_t k = 0; k < t.node.size(); ++k) d.trajectory.push_back(t.at(k).numbers<3>());
    }
    if (f.has("friction")) {
      d.friction = f["friction"].number();
      if (!(d.friction >= 0) || !std::isfinite(d.friction)) f["friction"].fail("must be a finite number >= 0 (the Coulomb coefficient)");
    }
    s.obstacles.push_back(d);
  }
}

// `contact: {distance, tolerance, maxContacts, frictionFacets, self}`; `self: true` or
// `self: {clearance, exclusion}` (engine/constraints/self_contact.hpp).
void parse_contact(const Field& f, SceneDef& s) {
  f.only_keys({"distance", "tolerance", "maxContacts", "frictionFacets", "self"});
  s.contact.where = f.where();
  if (f.has("self")) {
    const Field sf = f["self"];
    s.contact.self_where = sf.where();
    if (sf.node.IsMap()) {
      sf.only_keys({"clearance", "exclusion"});
      s.contact.self = true;
      if (sf.has("clearance")) {
        s.contact.self_clearance = sf["clearance"].number();
        if (!(s.contact.self_clearance >= 0) || !std::isfinite(s.contact.self_clearance))
          sf["clearance"].fail("must be a finite number >= 0 (the gap kept between the surfaces)");
      }
      if (sf.has("exclusion")) s.contact.self_exclusion = sf["exclusion"].positive();
    } else {
      s.contact.self = sf.boolean();
    }
  }
  if (f.has("frictionFacets")) {
    s.contact.friction_facets = f["frictionFacets"].integer();
    if (s.contact.friction_facets != 4 && s.contact.friction_facets != 8 && s.contact.friction_facets != 16)
      f["frictionFacets"].fail("must be 4, 8 or 16 (the sides of the polygon approximating the friction cone)");
  }
  if (f.has("distance")) s.contact.distance = f["distance"].positive();
  if (f.has("tolerance")) s.contact.tolerance = f["tolerance"].positive();
  if (f.has("maxContacts")) {
    s.contact.max_contacts = f["maxContacts"].integer();
    if (s.contact.max_contacts < 1 || s.contact.max_contacts > 1024) f["maxContacts"].fail("must lie in 1..1024");
  }
}

// The values of a swept input: `values: [...]` (design) or `range: [lo, hi]` with `count` (grid).
void parse_input_values(const Field& in, SweepDef& w, SweepInputDef& d, bool allow_values) {
  if (allow_values && in.has("values")) {
    if (in.has("range") || in.has("count")) in.fail("give values, or range with count, not both");
    const Field v = in["values"];
    if (!v.node.IsSequence() || v.node.size() == 0) v.fail("the list of values is empty");
    for (std::size_t k = 0; k < v.node.size(); ++k) d.values.push_back(v.at(k).number());
    d.lo = *std::min_element(d.values.begin(), d.values.end());
    d.hi = *std::max_element(d.values.begin(), d.values.end());
    d.count = int(d.values.size());
    return;
  }
  if (!in.has("range")) in.fail(allow_values ? "an input needs values: [...] or range: [lo, hi]" : "an input needs range: [lo, hi]");
  const auto r = in["range"].numbers<2>();
  d.lo = r[0];
  d.hi = r[1];
  if (!(d.lo < d.hi)) in["range"].fail("the range is empty (lo must be below hi)");
  if (w.sampling == Sampling::Grid) {
    if (!in.has("count")) in.fail("grid sampling needs count (grid points of this input)");
    d.count = in["count"].integer();
    if (d.count < 1) in["count"].fail("the sample count must be at least 1");
  }
}

// The values a design input takes (its list, or its grid points).
std::vector<double> design_values(const SweepInputDef& d) {
  if (!d.values.empty()) return d.values;
  std::vector<double> v;
  for (int k = 0; k < d.count; ++k) v.push_back(d.count == 1 ? 0.5 * (d.lo + d.hi) : d.lo + (d.hi - d.lo) * k / double(d.count - 1));
  return v;
}

LoadDef parse_load(const Field& f) {
  f.only_keys({"box", "sphere", "nodes", "region", "force", "forcePerNode"});
  LoadDef l;
  l.select = parse_selector(f, true);
  if (f.has("force") == f.has("forcePerNode")) f.fail("give force (total, split equally) or forcePerNode");
  l.per_node = f.has("forcePerNode");
  l.force = l.per_node ? f["forcePerNode"].numbers<3>() : f["force"].numbers<3>();
  return l;
}

std::vector<LoadDef> parse_load_list(const Field& f) {
  if (!f.node.IsSequence()) f.fail("expected a list of loads (selector and force)");
  std::vector<LoadDef> out;
  for (std::size_t i = 0; i < f.node.size(); ++i) out.push_back(parse_load(f.at(i)));
  return out;
}

void parse_control(const Field& f, SceneDef& s, const std::string* units) {
  f.only_keys({"period", "kp", "ki", "maxVariation", "targets", "periodsPerTarget", "input", "plant", "disturbance"});
  ControlDef& c = s.control;
  c.present = true;
  c.where = f.where();
  if (f.has("period")) c.period = f["period"].positive();
  if (!s.material.mass_density && !s.material.total_mass && f.has("plant") && f["plant"].has("dynamic") &&
      !(f["plant"].has("material")))
    f["plant"]["dynamic"].fail("a plant that moves in time needs mass: give material.massDensity or material.totalMass");
  if (f.has("kp")) c.kp = f["kp"].positive();
  if (f.has("ki")) c.ki = f["ki"].positive();
  if (s.effectors.empty()) f.fail("a control scenario needs an effector (its targets are effector positions)");
  if (s.sensors.empty()) f.fail("the closed loop runs in sensor space: the scene needs sensors");
  if (s.actuators.empty()) f.fail("a control scenario needs actuators");
  if (!f.has("targets")) f.fail("targets (a list of [x, y, z] via points for the first effector) are required");
  {
    const Field t = f["targets"];
    if (!t.node.IsSequence() || t.node.size() == 0) t.fail("expected a non-empty list of [x, y, z] points");
    for (std::size_t i = 0; i < t.node.size(); ++i) c.targets.push_back(t.at(i).numbers<3>());
  }
  if (f.has("periodsPerTarget")) {
    c.periods_per_target = f["periodsPerTarget"].integer();
    if (c.periods_per_target < 1) f["periodsPerTarget"].fail("must be at least 1");
  }
  if (f.has("input")) {
    const std::string k = f["input"].choice({"force", "pressure", "displacement", "volumeGrowth"});
    c.input = k == "force" || k == "pressure" ? ValueType::Force : ValueType::Displacement;
  }
  if (f.has("maxVariation")) {
    const Field v = f["maxVariation"];
    if (!v.node.IsSequence() || v.node.size() != s.actuators.size())
      v.fail("expected one number per actuator (" + std::to_string(s.actuators.size()) + ")");
    for (std::size_t i = 0; i < v.node.size(); ++i) c.max_variation.push_back(v.at(i).positive());
  }
  if (f.has("plant")) {
    const Field p = f["plant"];
    p.only_keys({"material", "massScale", "youngModulusScale", "gravityScale", "payload", "sensorResolution", "sensorNoise",
                 "seed", "deadZone", "lag", "dynamic"});
    if (p.has("dynamic")) {
      const Field d = p["dynamic"];
      d.only_keys({"dt", "rayleighStiffness", "rayleighMass"});
      if (!d.has("dt")) d.fail("dt (the plant's time step) is required");
      c.plant_dynamic = true;
      c.plant_motion.dt = d["dt"].positive();
      for (const char* k : {"rayleighStiffness", "rayleighMass"})
        if (d.has(k) && d[k].number() < 0) d[k].fail("must not be negative");
      if (d.has("rayleighStiffness")) c.plant_motion.rayleigh_stiffness = d["rayleighStiffness"].number();
      if (d.has("rayleighMass")) c.plant_motion.rayleigh_mass = d["rayleighMass"].number();
    }
    if (p.has("material")) {
      MaterialDef m;
      parse_material(p["material"], m, units);
      c.material = m;
    }
    if (p.has("massScale")) c.mass_scale = p["massScale"].positive();
    if (p.has("youngModulusScale")) c.young_scale = p["youngModulusScale"].positive();
    if (p.has("gravityScale")) {
      c.gravity_scale = p["gravityScale"].number();
      if (c.gravity_scale < 0) p["gravityScale"].fail("must not be negative");
    }
    if (p.has("payload")) c.payload = parse_load_list(p["payload"]);
    auto non_negative = [&](const char* key, double& out) {
      if (!p.has(key)) return;
      out = p[key].number();
      if (out < 0) p[key].fail("must not be negative");
    };
    non_negative("sensorResolution", c.sensor_resolution);
    non_negative("sensorNoise", c.sensor_noise);
    non_negative("deadZone", c.dead_zone);
    non_negative("lag", c.lag);
    if (p.has("seed")) c.seed = uint64_t(p["seed"].integer());
  }
  if (f.has("disturbance")) {
    const Field d = f["disturbance"];
    d.only_keys({"atPeriod", "loads"});
    if (!d.has("atPeriod") || !d.has("loads")) d.fail("a disturbance needs atPeriod and loads");
    c.disturbance_period = d["atPeriod"].integer();
    if (c.disturbance_period < 0) d["atPeriod"].fail("must not be negative");
    c.disturbance = parse_load_list(d["loads"]);
  }
}

void parse_cc_baseline(const Field& f, SceneDef& s) {
  f.only_keys({"sections", "samples", "seed", "range", "cases"});
  CcBaselineDef& c = s.cc_baseline;
  c.present = true;
  c.where = f.where();
  if (!f.has("sections") || !f.has("range")) f.fail("sections (three sensor names each) and range: [lo, hi] are required");
  const Field secs = f["sections"];
  if (!secs.node.IsSequence() || secs.node.size() == 0) secs.fail("expected a non-empty list of [sensor, sensor, sensor]");
  for (std::size_t i = 0; i < secs.node.size(); ++i) {
    const Field one = secs.at(i);
    if (!one.node.IsSequence() || one.node.size() != 3) one.fail("expected three sensor names");
    std::array<std::string, 3> names;
    for (std::size_t k = 0; k < 3; ++k) {
      names[k] = one.at(k).text();
      if (std::none_of(s.sensors.begin(), s.sensors.end(), [&](const SensorDef& z) { return z.name == names[k]; }))
        one.at(k).fail("no sensor is named '" + names[k] + "'");
    }
    c.sections.push_back(names);
  }
  if (f.has("samples")) {
    c.samples = f["samples"].integer();
    if (c.samples < 1) f["samples"].fail("must be at least 1");
  }
  if (f.has("seed")) c.seed = uint64_t(f["seed"].integer());
  const std::array<double, 2> r = f["range"].numbers<2>();
  if (!(r[0] <= r[1])) f["range"].fail("expected [lo, hi] with lo <= hi");
  c.lo = r[0];
  c.hi = r[1];
  if (f.has("cases")) {
    const Field cs = f["cases"];
    if (!cs.node.IsSequence()) cs.fail("expected a list of {name, loads}");
    for (std::size_t i = 0; i < cs.node.size(); ++i) {
      const Field one = cs.at(i);
      one.only_keys({"name", "loads"});
      CcBaselineDef::Case k;
      k.name = one.has("name") ? one["name"].text() : "case " + std::to_string(i);
      if (one.has("loads")) k.loads = parse_load_list(one["loads"]);
      c.cases.push_back(k);
    }
  }
  if (c.cases.empty()) c.cases.push_back({"free", {}});
  for (const ActuatorDef& a : s.actuators)
    if (a.value_type == ValueType::Free) f.fail("the study imposes every actuator's value: actuator '" + a.name + "' needs a valueType");
}

void parse_sweep(const Field& f, SceneDef& s) {
  f.only_keys({"type", "kind", "sampling", "samples", "seed", "scramble", "chainLength", "coldCheck", "inputs", "load", "target"});
  SweepDef& w = s.sweep;
  w.present = true;
  w.where = f.where();
  if (f.has("type") && f.has("kind")) f.fail("give kind (or its older name type), not both");
  const Field kf = f.has("kind") ? f["kind"] : f["type"];
  const std::string kind = f.has("kind") || f.has("type") ? kf.choice({"workspace", "reachability", "design"}) : "workspace";
  w.kind = kind == "reachability" ? SweepKind::Reachability : kind == "design" ? SweepKind::Design : SweepKind::Workspace;
  if (w.kind == SweepKind::Workspace && s.task != TaskKind::Forward)
    (f.has("kind") || f.has("type") ? kf : f).fail("a workspace sweep runs the forward task (task: forward)");
  if (w.kind == SweepKind::Design && s.task != TaskKind::Forward)
    kf.fail("a design sweep runs the forward task (task: forward) with its load actuator imposed");
  if (w.kind == SweepKind::Reachability && s.task != TaskKind::Inverse)
    kf.fail("a reachability sweep runs the inverse task (task: inverse)");
  if (f.has("sampling")) {
    const std::string k = f["sampling"].choice({"grid", "random", "lhs", "sobol"});
    w.sampling = k == "random" ? Sampling::Random : k == "lhs" ? Sampling::Lhs : k == "sobol" ? Sampling::Sobol : Sampling::Grid;
  }
  if (w.kind == SweepKind::Design && w.sampling != Sampling::Grid) f["sampling"].fail("a design sweep is a grid of designs (sampling: grid)");
  if (f.has("samples")) {
    w.samples = f["samples"].integer();
    if (w.samples < 1) f["samples"].fail("the sample count must be at least 1");
  }
  if (w.sampling != Sampling::Grid && w.samples == 0) f.fail("random, lhs and sobol sampling need `samples`");
  if (f.has("seed")) w.seed = uint64_t(f["seed"].integer());
  if (f.has("scramble")) {
    w.scramble = f["scramble"].boolean();
    if (w.scramble && w.sampling != Sampling::Sobol) f["scramble"].fail("scramble applies to sobol sampling");
  }
  if (f.has("chainLength")) {
    w.chain_length = f["chainLength"].integer();
    if (w.chain_length < 1) f["chainLength"].fail("must be at least 1");
    if (w.kind == SweepKind::Design) f["chainLength"].fail("a design sweep chains each design's load sweep; chainLength does not apply");
  }
  if (f.has("coldCheck")) {
    w.cold_check = f["coldCheck"].integer();
    if (w.cold_check < 0) f["coldCheck"].fail("must not be negative (0 turns the cold-start check off)");
  }
  if (!f.has("inputs")) f.fail("inputs (the swept actuators, targets or parameters) are required");
  const Field list = f["inputs"];
  if (!list.node.IsSequence() || list.node.size() == 0) list.fail("expected a non-empty list of inputs");
  for (std::size_t i = 0; i < list.node.size(); ++i) {
    const Field in = list.at(i);
    SweepInputDef d;
    d.where = in.where();
    if (w.kind == SweepKind::Workspace) {
      in.only_keys({"actuator", "range", "count"});
      if (!in.has("actuator") || !in.has("range")) in.fail("an input needs actuator and range: [lo, hi]");
      d.actuator = d.name = in["actuator"].text();
      parse_input_values(in, w, d, false);
      const auto it = std::find_if(s.actuators.begin(), s.actuators.end(), [&](const ActuatorDef& a) { return a.name == d.actuator; });
      if (it == s.actuators.end()) in["actuator"].fail("no actuator is named '" + d.actuator + "'");
      if (it->value_type == ValueType::Free) in["actuator"].fail("a swept actuator needs a valueType (force/displacement or pressure/volumeGrowth)");
      const bool force = it->value_type == ValueType::Force;
      if (d.lo < (force ? it->min_force : it->min_delta) || d.hi > (force ? it->max_force : it->max_delta))
        in["range"].fail("the range leaves the actuator's limits");
    } else if (w.kind == SweepKind::Reachability) {
      in.only_keys({"target", "range", "count"});
      if (!in.has("target")) in.fail("an input needs target: <effector>.<x|y|z> and range: [lo, hi]");
      d.name = in["target"].text();
      const std::size_t dot = d.name.rfind('.');
      const std::string eff = dot == std::string::npos ? d.name : d.name.substr(0, dot);
      const std::string ax = dot == std::string::npos ? "" : d.name.substr(dot + 1);
      if (ax != "x" && ax != "y" && ax != "z") in["target"].fail("expected <effector>.x, .y or .z, got '" + d.name + "'");
      d.axis = ax[0] - 'x';
      const auto it = std::find_if(s.effectors.begin(), s.effectors.end(), [&](const EffectorDef& e) { return e.name == eff; });
      if (it == s.effectors.end()) in["target"].fail("no effector is named '" + eff + "'");
      d.effector = int(it - s.effectors.begin());
      if (!it->use[d.axis]) in["target"].fail("effector '" + eff + "' does not control " + ax + " (useDirections)");
      if (!it->trajectory.empty()) in["target"].fail("effector '" + eff + "' has a trajectory; a reachability sweep sets its goals");
      parse_input_values(in, w, d, false);
    } else {
      in.only_keys({"parameter", "range", "count", "values"});
      if (!in.has("parameter")) in.fail("an input needs parameter: material.<key> or mesh.<generator parameter>");
      d.name = in["parameter"].text();
      parse_input_values(in, w, d, true);
      const std::vector<double> vals = design_values(d);
      if ((d.name == "material.youngModulus" || d.name == "material.poissonRatio") && s.material.hyper)
        in["parameter"].fail("'" + d.name + "' is a parameter of the linear material; the base material is " +
                             s.material.model);
      if (d.name == "material.youngModulus" || d.name == "material.massDensity" || d.name == "material.density") {
        for (double v : vals)
          if (!(v > 0)) in.fail(d.name + " must be positive, got " + std::to_string(v));
        if (d.name != "material.youngModulus" && s.material.total_mass)
          in["parameter"].fail("the material gives totalMass; a density sweep needs massDensity");
      } else if (d.name == "material.poissonRatio") {
        for (double v : vals)
          if (!(v > -1 && v < 0.5)) in.fail("material.poissonRatio must lie in (-1, 0.5), got " + std::to_string(v));
      } else if (d.name.rfind("mesh.", 0) == 0 && s.surface_mesh.present()) {
        // a mesh meshed from surfaces: its size (a mesh-convergence study), meshed again per design
        if (d.name != "mesh.size") in["parameter"].fail("a mesh from surfaces takes mesh.size as a design parameter");
        for (double v : vals)
          if (!(v > 0)) in.fail("mesh.size must be positive, got " + std::to_string(v));
      } else if (d.name.rfind("mesh.", 0) == 0) {
        if (s.generator.kind.empty())
          in["parameter"].fail("mesh parameters need a generated mesh (mesh: {generator: ...}) or one meshed from "
                               "surfaces (mesh: {surface: ...}, parameter mesh.size)");
        for (double v : vals)
          if (const std::string e = check_generator(s.generator, {{d.name.substr(5), v}}); !e.empty())
            in.fail("mesh." + e);
      } else {
        in["parameter"].fail("'" + d.name + "' is not a design parameter (material.youngModulus, material.poissonRatio, "
                             "material.massDensity or mesh.<generator parameter>)");
      }
    }
    for (const auto& other : w.inputs)
      if (other.name == d.name) in.fail("'" + d.name + "' is swept twice");
    w.inputs.push_back(d);
  }
  if (w.sampling == Sampling::Sobol && w.inputs.size() > 21) list.fail("sobol sampling supports at most 21 inputs");
  if (w.kind == SweepKind::Design) {
    // every combination of the geometry parameters must make a valid mesh
    std::vector<std::size_t> geo;
    for (std::size_t i = 0; i < w.inputs.size(); ++i)
      if (w.inputs[i].name.rfind("mesh.", 0) == 0) geo.push_back(i);
    std::vector<std::size_t> idx(geo.size(), 0);
    for (bool more = !geo.empty() && !s.generator.kind.empty(); more;) {
      std::vector<std::pair<std::string, double>> over;
      for (std::size_t k = 0; k < geo.size(); ++k) over.emplace_back(w.inputs[geo[k]].name.substr(5), design_values(w.inputs[geo[k]])[idx[k]]);
      if (const std::string e = check_generator(s.generator, over); !e.empty()) {
        std::string combo;
        for (const auto& [k, v] : over) combo += (combo.empty() ? "" : ", ") + k + " = " + std::to_string(v);
        const std::string name = "mesh." + e.substr(0, e.find(':'));
        const auto at = std::find_if(geo.begin(), geo.end(), [&](std::size_t g) { return w.inputs[g].name == name; });
        throw InputError((at != geo.end() ? w.inputs[*at].where : list.where()) + ": the design (" + combo + ") is invalid: mesh." + e);
      }
      more = false;
      for (std::size_t k = 0; k < geo.size() && !more; ++k) {
        if (++idx[k] < design_values(w.inputs[geo[k]]).size()) more = true;
        else idx[k] = 0;
      }
    }
    if (!f.has("load")) f.fail("a design sweep needs load: {actuator: NAME, values: [...]} (run on every design)");
    const Field l = f["load"];
    l.only_keys({"actuator", "values"});
    if (!l.has("actuator") || !l.has("values")) l.fail("load needs actuator and values: [...]");
    w.load_actuator = l["actuator"].text();
    const auto it = std::find_if(s.actuators.begin(), s.actuators.end(), [&](const ActuatorDef& a) { return a.name == w.load_actuator; });
    if (it == s.actuators.end()) l["actuator"].fail("no actuator is named '" + w.load_actuator + "'");
    if (it->value_type == ValueType::Free) l["actuator"].fail("the load actuator needs a valueType (force/displacement or pressure/volumeGrowth)");
    const Field v = l["values"];
    if (!v.node.IsSequence() || v.node.size() == 0) v.fail("the list of load values is empty");
    const bool force = it->value_type == ValueType::Force;
    for (std::size_t k = 0; k < v.node.size(); ++k) {
      const double x = v.at(k).number();
      if (x < (force ? it->min_force : it->min_delta) || x > (force ? it->max_force : it->max_delta))
        v.at(k).fail("the load leaves the actuator's limits");
      w.loads.push_back(x);
    }
    if (s.effectors.empty() && s.generator.kind.empty())
      f.fail("a design sweep measures a tip: give an effector (or use a generated mesh, whose tip face is known)");
    if (f.has("target")) {
      const Field t = f["target"];
      t.only_keys({"metric", "value", "load"});
      if (!t.has("value") || !t.has("load")) t.fail("target needs value and load (the design goal: metric = value at load)");
      w.has_target = true;
      if (t.has("metric"))
        w.target_metric = t["metric"].choice({"elongation", "tipDisplacement"}) == "elongation" ? DesignMetric::Elongation
                                                                                             : DesignMetric::TipDisplacement;
      w.target_value = t["value"].number();
      w.target_load = t["load"].number();
      const auto [lo, hi] = std::minmax_element(w.loads.begin(), w.loads.end());
      if (w.target_load < *lo || w.target_load > *hi) t["load"].fail("the target load lies outside the load values");
    }
  } else {
    if (f.has("load")) f["load"].fail("load applies to design sweeps");
    if (f.has("target")) f["target"].fail("target applies to design sweeps");
  }
}

// A scene file, mesh or surface must be a regular file: a directory is refused, and a FIFO or
// device would block in open() or never end.
void check_regular_file(const std::string& path, const char* what) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw InputError(path + ": " + what + " not found");
  if (fs::is_directory(st)) throw InputError(path + ": is a directory, not a " + std::string(what));
  if (!fs::is_regular_file(st)) throw InputError(path + ": not a regular file (a FIFO or device?)");
}

// yaml-cpp keeps one of two equal keys of a mapping without a word: refused, naming both lines.
// `budget` bounds the nodes visited: aliases share nodes, so a "billion laughs" file of a few
// lines expands to 10^9 nodes when walked.
void check_duplicate_keys(const std::string& file, const YAML::Node& node, const std::string& where, int depth,
                          long& budget) {
  if (depth > 64) throw InputError(file + ":" + std::to_string(node.Mark().line + 1) + ": nested more than 64 levels deep");
  if (--budget < 0)
    throw InputError(file + ": more than 1,000,000 YAML nodes once aliases are expanded (an alias bomb?)");
  if (node.IsMap()) {
    std::map<std::string, int> seen;
    for (const auto& kv : node) {
      if (kv.first.IsScalar()) {
        const std::string k = kv.first.Scalar();
        const int line = kv.first.Mark().line + 1;
        const auto [it, fresh] = seen.emplace(k, line);
        if (!fresh)
          throw InputError(file + ":" + std::to_string(line) + ": " + (where.empty() ? k : where + "." + k) +
                           ": duplicate key (first given on line " + std::to_string(it->second) + ")");
        check_duplicate_keys(file, kv.second, where.empty() ? k : where + "." + k, depth + 1, budget);
      } else {
        check_duplicate_keys(file, kv.second, where, depth + 1, budget);
      }
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i)
      check_duplicate_keys(file, node[i], where + "[" + std::to_string(i) + "]", depth + 1, budget);
  }
}

}  // namespace

SceneDef load_scene(const std::string& path) {
  check_regular_file(path, "scene file");
  std::string text;
  {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    if (!in.good() && !in.eof()) throw InputError(path + ": the scene file cannot be read");
    text = ss.str();
  }
  return parse_scene(text, path, fs::path(path).parent_path().string(), false);
}

SceneDef parse_scene(const std::string& text, const std::string& path, const std::string& base_dir, bool mesh_given) {
  SceneDef s;
  s.path = path;
  s.base_dir = base_dir;
  // A second document: a '---' (or '...' then more) at column 0 after content. Found in the
  // text: yaml-cpp's LoadAll loops forever on some malformed input (found by fuzz_scene).
  {
    bool content = false, ended = false;
    std::size_t line = 0, at = 0;
    while (at <= text.size()) {
      const std::size_t end = std::min(text.find('\n', at), text.size());
      const std::string_view l(text.data() + at, end - at);
      ++line;
      const bool marker = l.substr(0, 3) == "---" && (l.size() == 3 || l[3] == ' ' || l[3] == '\t' || l[3] == '\r');
      const bool blank = l.find_first_not_of(" \t\r") == std::string_view::npos || l.front() == '#';
      if (marker && content) throw InputError(path + ":" + std::to_string(line) + ": a second YAML document ('---'): a scene file holds one");
      if (l.substr(0, 3) == "...") ended = content;
      else if (!blank && !marker) {
        if (ended) throw InputError(path + ":" + std::to_string(line) + ": content after the end of the YAML document ('...')");
        content = true;
      }
      at = end + 1;
    }
  }
  // Flow collections nested deeper than a scene ever needs ([[[[...]]]]): refused by name, where
  // yaml-cpp's own depth guard says only "bad file".
  {
    constexpr int kMaxFlowDepth = 64;
    int depth = 0;
    std::size_t line = 1;
    char quote = 0;
    bool comment = false;
    for (std::size_t i = 0; i < text.size(); ++i) {
      const char c = text[i];
      if (c == '\n') {
        ++line;
        comment = false;
        if (quote == '\'') quote = 0;  // a single-quoted scalar does not span lines in a scene
        continue;
      }
      if (comment) continue;
      if (quote) {
        if (c == quote && (quote == '\'' || text[i - 1] != '\\')) quote = 0;
        continue;
      }
      if (c == '"' || c == '\'') quote = c;
      else if (c == '#' && (i == 0 || text[i - 1] == ' ' || text[i - 1] == '\t' || text[i - 1] == '\n')) comment = true;
      else if (c == '[' || c == '{') {
        if (++depth > kMaxFlowDepth)
          throw InputError(path + ":" + std::to_string(line) + ": YAML nested more than " + std::to_string(kMaxFlowDepth) +
                           " levels deep ('[' or '{' inside one another); a scene needs a few");
      } else if ((c == ']' || c == '}') && depth > 0)
        --depth;
    }
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    if (e.msg == "bad file")  // yaml-cpp's message for its depth guard and unreadable input
      throw InputError(path + ":" + std::to_string(e.mark.line + 1) +
                       ": the YAML could not be parsed (nested too deeply, or not text)");
    throw InputError(path + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
  if (!root.IsDefined() || root.IsNull()) throw InputError(path + ": the scene file is empty");
  long budget = 1000000;
  check_duplicate_keys(path, root, "", 0, budget);
  const Field top{&s.path, root, ""};
  if (!root.IsMap()) throw InputError(path + ": a scene file is a YAML mapping of keys");
  top.only_keys({"units", "mesh", "transform", "material", "materials", "gravity", "fixed", "loads",
                 "formulation", "method", "solver", "task", "mode", "steps", "name", "description", "effectors",
                 "actuators", "sensors", "epsilon", "epsilonScaling", "barycentricTolerance", "pointMapping", "stepsPerGoal", "freeMotionActuation",
                 "lambdaTolerance", "effectorTolerance", "goalTolerance", "sweep", "dynamic", "control", "ccBaseline",
                 "obstacles", "contact", "bodies"});

  if (top.has("units")) {
    s.units_name = top["units"].text();
    s.units = s.units_name == "SI" ? Units::SI : s.units_name == "mm-kg-s" ? Units::MmKgS : Units::Other;
  }
  if (top.has("bodies")) {
    if (mesh_given) top["bodies"].fail("the mesh is given in memory: the scene must not list bodies");
    if (top.has("mesh")) top["mesh"].fail("give either mesh (one body) or bodies (several), not both");
    if (top.has("transform")) top["transform"].fail("with bodies, each body has its own transform");
    parse_bodies(top["bodies"], s, top.has("units") ? &s.units_name : nullptr);
  } else if (mesh_given) {
    if (top.has("mesh")) top["mesh"].fail("the mesh is given in memory: the scene must not name one too");
  } else if (!top.has("mesh")) {
    top.fail("the key 'mesh' (the volume mesh file) is required");
  } else if (top["mesh"].node.IsMap() && top["mesh"].has("surface")) {
    mesh_from_surface(top["mesh"], s.base_dir, s.surface_mesh);
  } else if (top["mesh"].node.IsMap()) {
    s.generator = parse_mesh_generator(top["mesh"].node, s.path, "mesh");
  } else {
    const fs::path mesh = top["mesh"].text();
    s.mesh_path = (mesh.is_absolute() ? mesh : fs::path(s.base_dir) / mesh).lexically_normal().string();
    if (const std::string why = file_problem(s.mesh_path, "mesh file"); !why.empty()) top["mesh"].fail(why);
  }
  if (top.has("transform")) parse_transform(top["transform"], s.transform);
  if (!top.has("material")) top.fail("the key 'material' is required");
  const std::string* units = top.has("units") ? &s.units_name : nullptr;
  parse_material(top["material"], s.material, units);
  if (top.has("materials")) {
    const Field list = top["materials"];
    if (!list.node.IsSequence()) list.fail("expected a list");
    for (std::size_t i = 0; i < list.node.size(); ++i) {
      const Field f = list.at(i);
      f.only_keys({"box", "sphere", "region", "youngModulus", "poissonRatio", "add", TENDRIL_HYPER_KEYS});
      MaterialRegionDef r;
      r.where = f.where();
      r.select = parse_selector(f, false);
      r.hyper = parse_hyper(f, units);
      if (!r.hyper) {
        if (!f.has("youngModulus")) f.fail("youngModulus is required");
        r.young = f["youngModulus"].positive();
        // a linear entry over a hyperelastic base material has no Poisson ratio to inherit
        if (!f.has("poissonRatio") && s.material.hyper) f.fail("poissonRatio is required (the base material is hyperelastic)");
        r.poisson = f.has("poissonRatio") ? f["poissonRatio"].number() : s.material.poisson;
        if (!(r.poisson > -1 && r.poisson < 0.5)) f["poissonRatio"].fail("must lie in (-1, 0.5)");
      }
      if (f.has("add")) r.add = f["add"].boolean();
      s.materials.push_back(r);
    }
  }
  if (top.has("gravity")) s.gravity = top["gravity"].numbers<3>();
  if (top.has("fixed")) {
    const Field list = top["fixed"];
    if (!list.node.IsSequence()) list.fail("expected a list of node selections");
    for (std::size_t i = 0; i < list.node.size(); ++i) {
      const Field f = list.at(i);
      f.only_keys({"box", "sphere", "nodes", "region", "axes", "displacement", "rotation"});
      FixedDef d;
      d.select = parse_selector(f, true);
      if (f.has("axes")) d.axes = parse_axes(f["axes"]);
      if (f.has("displacement")) d.displacement = f["displacement"].numbers<3>();
      if (f.has("rotation")) {
        const Field r = f["rotation"];
        r.only_keys({"center", "axis", "angle"});
        if (!r.has("axis") || !r.has("angle")) r.fail("a rotation needs axis and angle (degrees); center defaults to 0");
        d.has_rotation = true;
        if (r.has("center")) d.rotation_center = r["center"].numbers<3>();
        d.rotation_axis = r["axis"].numbers<3>();
        if (d.rotation_axis == std::array<double, 3>{}) r["axis"].fail("the axis must not be zero");
        d.rotation_angle_deg = r["angle"].number();
      }
      s.fixed.push_back(d);
    }
  }
  if (top.has("loads")) {
    const Field list = top["loads"];
    if (!list.node.IsSequence()) list.fail("expected a list of loads");
    for (std::size_t i = 0; i < list.node.size(); ++i) s.loads.push_back(parse_load(list.at(i)));
  }
  if (top.has("formulation"))
    s.formulation = top["formulation"].choice({"corotational", "linear"}) == "linear" ? Formulation::Linear
                                                                                      : Formulation::Corotational;
  if (top.has("method"))
    s.method = top["method"].choice({"polar", "large"}) == "large" ? kernels::RotationMethod::Large
                                                                   : kernels::RotationMethod::Polar;
  if (top.has("solver")) parse_solver(top["solver"], s.solver);
  if (top.has("task")) {
    const std::string t = top["task"].choice({"static", "forward", "inverse", "forward_kinematics", "dynamic"});
    s.task = t == "forward"              ? TaskKind::Forward
             : t == "dynamic"            ? TaskKind::Dynamic
             : t == "inverse"            ? TaskKind::Inverse
             : t == "forward_kinematics" ? TaskKind::ForwardKinematics
                                         : TaskKind::Static;
  }
  if (top.has("effectors")) parse_effectors(top["effectors"], s);
  if (top.has("actuators")) parse_actuators(top["actuators"], s, top.has("sweep"));
  if (top.has("sensors")) parse_sensors(top["sensors"], s);
  if (top.has("obstacles")) parse_obstacles(top["obstacles"], s);
  if (top.has("contact")) {
    parse_contact(top["contact"], s);
    if (s.obstacles.empty() && !s.contact.self) top["contact"].fail("contact options need obstacles or self: true");
  }
  if (top.has("epsilon")) {
    s.epsilon = top["epsilon"].number();
    if (s.epsilon < 0) top["epsilon"].fail("must not be negative");
  }
  if (top.has("epsilonScaling")) s.epsilon_trace_scaling = top["epsilonScaling"].choice({"sofa", "trace"}) == "trace";
  if (top.has("barycentricTolerance")) s.barycentric_tolerance = top["barycentricTolerance"].positive();
  if (top.has("pointMapping"))
    s.point_mapping = top["pointMapping"].choice({"sofa", "deepest"}) == "sofa" ? PointMapping::Sofa : PointMapping::Deepest;
  if (top.has("stepsPerGoal")) {
    s.steps_per_goal = top["stepsPerGoal"].integer();
    if (s.steps_per_goal < 1) top["stepsPerGoal"].fail("must be at least 1");
  }
  if (top.has("freeMotionActuation"))
    s.free_motion_keeps_actuation = top["freeMotionActuation"].choice({"zero", "previous"}) == "previous";
  if (top.has("lambdaTolerance")) s.lambda_tolerance = top["lambdaTolerance"].positive();
  if (top.has("effectorTolerance")) s.effector_tolerance = top["effectorTolerance"].positive();
  if (top.has("goalTolerance")) {
    const Field g = top["goalTolerance"];
    if (g.node.IsMap()) {
      g.only_keys({"relative"});
      if (!g.has("relative")) g.fail("expected a length, or {relative: R} (R times the body size)");
      s.goal_tolerance = g["relative"].positive();
      s.goal_tolerance_relative = true;
    } else {
      s.goal_tolerance = g.positive();
      s.goal_tolerance_relative = false;
    }
  }
  if (top.has("sweep")) parse_sweep(top["sweep"], s);
  if (top.has("control")) parse_control(top["control"], s, top.has("units") ? &s.units_name : nullptr);
  if (top.has("ccBaseline")) parse_cc_baseline(top["ccBaseline"], s);
  {
    std::set<std::string> names;
    auto unique = [&](const std::string& n, const std::string& where) {
      if (!names.insert(n).second) throw InputError(where + ": the name '" + n + "' is used twice");
    };
    for (const auto& e : s.effectors) unique(e.name, e.where);
    for (const auto& a : s.actuators) unique(a.name, a.where);
    for (const auto& d : s.sensors) unique(d.name, d.where);
  }
  if (s.task == TaskKind::Inverse && s.effectors.empty()) top["task"].fail("an inverse task needs effectors");
  if (s.task == TaskKind::ForwardKinematics &&
      std::none_of(s.sensors.begin(), s.sensors.end(), [](const SensorDef& d) { return d.target || !d.trajectory.empty(); }))
    top["task"].fail("a forward_kinematics task needs sensors with targetLength or trajectory");
  if (s.task != TaskKind::Static && s.solver.linear != LinearSolverKind::Cholmod)
    top.fail("forward, inverse and dynamic tasks need solver.linear: cholmod (the compliance W = H K^-1 H^T uses the "
             "factor)");
  if (s.task == TaskKind::Dynamic) {
    if (!top.has("dynamic")) top["task"].fail("a dynamic task needs a dynamic: {dt: ..., steps: ...} block");
    parse_dynamic(top["dynamic"], s.dynamic);
    if (!s.material.mass_density && !s.material.total_mass)
      top["material"].fail("a dynamic task needs mass: give material.massDensity or material.totalMass");
    if (top.has("mode")) top["mode"].fail("a dynamic task has its own stepping (dynamic.steps): leave mode out");
    if (s.sweep.present) top["sweep"].fail("a dynamic task cannot be swept");
    if (s.dynamic.inverse) {
      if (s.effectors.empty()) top["dynamic"]["inverse"].fail("inverse dynamics needs effectors (their goals are tracked)");
      if (std::none_of(s.actuators.begin(), s.actuators.end(), [](const ActuatorDef& a) { return a.value_type == ValueType::Free; }))
        top["dynamic"]["inverse"].fail("inverse dynamics needs free actuators (no valueType), whose multipliers the QP chooses");
      if (s.dynamic.scheme == DynamicScheme::BackwardEuler)
        top["dynamic"]["scheme"].fail("inverse dynamics runs the semi-implicit scheme (SOFA's: one linearization and one "
                                      "QP per step); backwardEuler is for forward dynamics");
    }
  } else if (top.has("dynamic")) {
    top["dynamic"].fail("only a dynamic task (task: dynamic) takes a dynamic block");
  }
  if (top.has("mode"))
    s.mode = top["mode"].choice({"converged", "steps"}) == "steps" ? StaticMode::Steps : StaticMode::Converged;
  if (top.has("steps")) {
    s.steps = top["steps"].integer();
    if (s.steps < 1) top["steps"].fail("must be at least 1");
  }
  const bool newton_given = top.has("solver") && top["solver"].has("newton");
  if (s.solver.newton == NewtonKind::Modified &&
      (s.mode != StaticMode::Converged || s.solver.linear != LinearSolverKind::Cholmod || s.task == TaskKind::Static))
    top["solver"]["newton"].fail("modified Newton needs mode: converged, solver.linear: cholmod and a forward, inverse "
                                 "or forward_kinematics task");
  // a sweep's failing samples are reported as such, without the costly dynamic fallback, unless asked
  if (s.sweep.present && !(top.has("solver") && top["solver"].has("pseudoTransient"))) s.solver.pseudo_transient = false;
  // sweeps solve many nearby equilibria: kept factors by default there
  if (!newton_given && s.sweep.present && s.mode == StaticMode::Converged &&
      s.solver.linear == LinearSolverKind::Cholmod && s.task != TaskKind::Static)
    s.solver.newton = NewtonKind::Modified;
  if (s.solver.refactor_drift > 0 && (s.mode != StaticMode::Steps || s.solver.linear != LinearSolverKind::Cholmod))
    top["solver"]["refactorDrift"].fail("the real-time mode needs mode: steps and solver.linear: cholmod");
  if (s.any_contact()) {
    // contact rows join the QP of the converged constrained solve (docs/contact.md); the field
    // named is the obstacles', or contact.self's where there are none
    const Field contact_field = s.obstacles.empty() ? top["contact"]["self"] : top["obstacles"];
    if (s.solver.linear != LinearSolverKind::Cholmod)
      contact_field.fail("contact needs solver.linear: cholmod (its compliance uses the factor)");
    // workspace and reachability sweeps solve each sample with the contact rows like a forward or
    // inverse goal; a design sweep rebuilds the body, whose rest shape could enter an obstacle, and
    // friction would make a sample's answer depend on the sample before it in its chain
    if (s.sweep.present && s.sweep.kind == SweepKind::Design)
      contact_field.fail("contact is not yet available in design sweeps");
    if (s.sweep.present)
      for (std::size_t i = 0; i < s.obstacles.size(); ++i)
        if (s.obstacles[i].friction > 0)
          top["obstacles"].at(i)["friction"].fail("friction is not available in sweeps: a sample starts from the one "
                                                  "before it in its chain, and friction would make its answer depend on "
                                                  "that path");
    if (top.has("control")) contact_field.fail("contact is not yet available in tendril control");
    // friction is solved in the forward problem's QP (a minimization whose answer is Coulomb's);
    // in the inverse one the tangential forces would be free to serve the goal
    if (s.task == TaskKind::Inverse || s.task == TaskKind::ForwardKinematics || (s.task == TaskKind::Dynamic && s.dynamic.inverse))
      for (std::size_t i = 0; i < s.obstacles.size(); ++i)
        if (s.obstacles[i].friction > 0)
          top["obstacles"].at(i)["friction"].fail("friction is not yet available in the inverse and forward_kinematics "
                                                  "tasks nor in inverse dynamics (task: static, forward and dynamic take "
                                                  "it; docs/contact.md)");
    // a moving obstacle is followed in increments only in converged mode
    if (s.mode == StaticMode::Steps || s.task == TaskKind::Dynamic)
      for (std::size_t i = 0; i < s.obstacles.size(); ++i)
        if (!s.obstacles[i].trajectory.empty())
          top["obstacles"].at(i)["trajectory"].fail("a moving obstacle needs mode: converged (steps mode and dynamic "
                                                    "tasks would move it a whole goal's translation in one step)");
  }
  if (!s.bodies.empty() && s.sweep.present) top["bodies"].fail("several bodies are not yet available in sweeps");
  return s;
}

}  // namespace tendril
