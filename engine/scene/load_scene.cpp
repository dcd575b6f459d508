#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <set>
#include <string>

#include "engine/error.hpp"
#include "engine/scene/scene_def.hpp"

namespace tendril {

namespace {

namespace fs = std::filesystem;

// A YAML node together with the dotted field path that reached it, for messages.
struct Field {
  const std::string* file;
  YAML::Node node;
  std::string path;

  std::string where() const {
    const int line = node.Mark().line;
    return *file + (line >= 0 ? ":" + std::to_string(line + 1) : std::string()) + ": " + path;
  }
  [[noreturn]] void fail(const std::string& what) const { throw InputError(where() + ": " + what); }
  bool has(const char* key) const { return node.IsMap() && node[key].IsDefined() && !node[key].IsNull(); }
  Field operator[](const char* key) const { return {file, node[key], path.empty() ? key : path + "." + key}; }
  Field at(std::size_t i) const { return {file, node[i], path + "[" + std::to_string(i) + "]"}; }

  void only_keys(std::initializer_list<const char*> allowed) const {
    if (!node.IsMap()) fail("expected a mapping of keys");
    std::set<std::string> ok(allowed.begin(), allowed.end());
    for (const auto& kv : node) {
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
      fail("expected a number, got '" + node.Scalar() + "'");
    }
    if (!std::isfinite(v)) fail("must be a finite number, got '" + node.Scalar() + "'");
    return v;
  }
  int integer() const {
    if (!node.IsScalar()) fail("expected an integer");
    try {
      return node.as<int>();
    } catch (const YAML::Exception&) {
      fail("expected an integer, got '" + node.Scalar() + "'");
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
    fail("'" + v + "' is not one of: " + list);
  }
  double positive() const {
    const double v = number();
    if (!(v > 0)) fail("must be positive, got " + node.Scalar());
    return v;
  }
};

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

void parse_material(const Field& f, MaterialDef& m) {
  f.only_keys({"youngModulus", "poissonRatio", "massDensity", "totalMass"});
  if (!f.has("youngModulus")) f.fail("youngModulus is required");
  if (!f.has("poissonRatio")) f.fail("poissonRatio is required");
  m.where = f.where();
  m.young = f["youngModulus"].positive();
  m.poisson = f["poissonRatio"].number();
  if (!(m.poisson > -1 && m.poisson < 0.5))
    f["poissonRatio"].fail("must lie in (-1, 0.5): 0.5 is incompressible, which linear tetrahedra cannot model");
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

void parse_solver(const Field& f, SolverDef& s) {
  f.only_keys({"linear", "tolerance", "incrementTolerance", "maxIterations", "loadIncrements", "preconditioner",
               "pcgTolerance", "pcgMaxIterations", "factorization", "ordering"});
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
  if (f.has("factorization")) s.factor = f["factorization"].choice({"auto", "supernodal", "simplicial"});
  if (f.has("ordering")) s.ordering = f["ordering"].choice({"auto", "amd", "metis", "natural"});
}

}  // namespace

SceneDef load_scene(const std::string& path) {
  SceneDef s;
  s.path = path;
  if (!fs::exists(path)) throw InputError(path + ": scene file not found");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw InputError(path + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
  const Field top{&s.path, root, ""};
  if (!root.IsMap()) throw InputError(path + ": a scene file is a YAML mapping of keys");
  top.only_keys({"units", "mesh", "transform", "material", "materials", "gravity", "fixed", "loads",
                 "formulation", "method", "solver", "task", "mode", "steps", "name", "description"});

  if (top.has("units")) s.units = top["units"].text();
  if (!top.has("mesh")) top.fail("the key 'mesh' (the volume mesh file) is required");
  {
    const fs::path mesh = top["mesh"].text();
    s.mesh_path = (mesh.is_absolute() ? mesh : fs::path(path).parent_path() / mesh).lexically_normal().string();
    if (!fs::exists(s.mesh_path)) top["mesh"].fail("mesh file not found: " + s.mesh_path);
  }
  if (top.has("transform")) {
    const Field t = top["transform"];
    t.only_keys({"rotation", "translation", "scale"});
    if (t.has("rotation")) s.transform.rotation_deg = t["rotation"].numbers<3>();
    if (t.has("translation")) s.transform.translation = t["translation"].numbers<3>();
    if (t.has("scale")) s.transform.scale = t["scale"].positive();
  }
  if (!top.has("material")) top.fail("the key 'material' is required");
  parse_material(top["material"], s.material);
  if (top.has("materials")) {
    const Field list = top["materials"];
    if (!list.node.IsSequence()) list.fail("expected a list");
    for (std::size_t i = 0; i < list.node.size(); ++i) {
      const Field f = list.at(i);
      f.only_keys({"box", "sphere", "region", "youngModulus", "poissonRatio", "add"});
      MaterialRegionDef r;
      r.where = f.where();
      r.select = parse_selector(f, false);
      if (!f.has("youngModulus")) f.fail("youngModulus is required");
      r.young = f["youngModulus"].positive();
      r.poisson = f.has("poissonRatio") ? f["poissonRatio"].number() : s.material.poisson;
      if (!(r.poisson > -1 && r.poisson < 0.5)) f["poissonRatio"].fail("must lie in (-1, 0.5)");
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
    for (std::size_t i = 0; i < list.node.size(); ++i) {
      const Field f = list.at(i);
      f.only_keys({"box", "sphere", "nodes", "region", "force", "forcePerNode"});
      LoadDef l;
      l.select = parse_selector(f, true);
      if (f.has("force") == f.has("forcePerNode")) f.fail("give force (total, split equally) or forcePerNode");
      l.per_node = f.has("forcePerNode");
      l.force = l.per_node ? f["forcePerNode"].numbers<3>() : f["force"].numbers<3>();
      s.loads.push_back(l);
    }
  }
  if (top.has("formulation"))
    s.formulation = top["formulation"].choice({"corotational", "linear"}) == "linear" ? Formulation::Linear
                                                                                      : Formulation::Corotational;
  if (top.has("method"))
    s.method = top["method"].choice({"polar", "large"}) == "large" ? kernels::RotationMethod::Large
                                                                   : kernels::RotationMethod::Polar;
  if (top.has("solver")) parse_solver(top["solver"], s.solver);
  if (top.has("task")) top["task"].choice({"static"});
  if (top.has("mode"))
    s.mode = top["mode"].choice({"converged", "steps"}) == "steps" ? StaticMode::Steps : StaticMode::Converged;
  if (top.has("steps")) {
    s.steps = top["steps"].integer();
    if (s.steps < 1) top["steps"].fail("must be at least 1");
  }
  return s;
}

}  // namespace tendril
