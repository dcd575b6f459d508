#include "engine/render/render_result.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include "engine/error.hpp"
#include "engine/model.hpp"
#include "engine/output/write_results.hpp"
#include "engine/scene/scene_def.hpp"
#include "engine/state.hpp"
#include "engine/mesh_io/read_mesh.hpp"
#include "engine/render/gif.hpp"
#include "engine/render/obstacle_mesh.hpp"

namespace tendril::render {

namespace {

namespace fs = std::filesystem;

std::vector<double> read_displacements(const std::string& path, int32_t n_nodes) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot read (a run writes it beside result.json)");
  std::string line;
  std::getline(in, line);
  if (line.rfind("node,ux,uy,uz", 0) != 0) throw InputError(path + ":1: expected the header node,ux,uy,uz");
  std::vector<double> u(3 * static_cast<std::size_t>(n_nodes), 0.0);
  int lineno = 1, rows = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    long node = -1;
    double x = 0, y = 0, z = 0;
    char c1 = 0, c2 = 0, c3 = 0;
    std::istringstream ss(line);
    if (!(ss >> node >> c1 >> x >> c2 >> y >> c3 >> z) || c1 != ',' || c2 != ',' || c3 != ',' || node < 0 ||
        node >= n_nodes || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
      throw InputError(path + ":" + std::to_string(lineno) + ": expected node,ux,uy,uz with a node of the mesh and finite values");
    u[3 * node] = x, u[3 * node + 1] = y, u[3 * node + 2] = z;
    ++rows;
  }
  if (rows != n_nodes)
    throw InputError(path + ": " + std::to_string(rows) + " rows for a mesh of " + std::to_string(n_nodes) +
                     " nodes (was the scene's mesh changed after the run?)");
  return u;
}

std::array<double, 3> mapped(const Model& m, const std::vector<double>& x, const MappedPoint& p) {
  std::array<double, 3> out{0, 0, 0};
  for (int k = 0; k < 4; ++k) {
    const int32_t n = m.tets[4 * static_cast<std::size_t>(p.tet) + k];
    for (int d = 0; d < 3; ++d) out[d] += p.w[k] * x[3 * static_cast<std::size_t>(n) + d];
  }
  return out;
}

// The steps of a series, in order: the file="..." attributes of steps.pvd.
std::vector<std::string> pvd_files(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": not found (a sequence needs a run in steps mode or a dynamic run)");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  std::vector<std::string> files;
  for (std::size_t p = text.find("file=\""); p != std::string::npos; p = text.find("file=\"", p + 6)) {
    const std::size_t e = text.find('"', p + 6);
    if (e == std::string::npos) throw InputError(path + ": a file=\" attribute is not closed");
    files.push_back((fs::path(path).parent_path() / text.substr(p + 6, e - p - 6)).string());
  }
  if (files.empty()) throw InputError(path + ": lists no steps");
  return files;
}

struct Surface {
  RenderGeometry g;
  std::vector<int32_t> node;      // surface vertex -> mesh node
  std::vector<int32_t> face_tet;  // surface triangle -> element
};

// boundary faces (one tetrahedron only), oriented out of the solid
Surface boundary(const Model& m) {
  static const int fv[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  std::map<std::array<int32_t, 3>, std::pair<int, std::array<int32_t, 4>>> faces;  // sorted -> (count, tri + tet)
  for (int32_t e = 0; e < m.n_tets; ++e)
    for (const auto& f : fv) {
      const int32_t* t = &m.tets[4 * static_cast<std::size_t>(e)];
      std::array<int32_t, 3> key{t[f[0]], t[f[1]], t[f[2]]};
      const std::array<int32_t, 4> tri{t[f[0]], t[f[1]], t[f[2]], e};
      std::sort(key.begin(), key.end());
      auto& entry = faces[key];
      ++entry.first;
      entry.second = tri;
    }
  Surface s;
  std::vector<int32_t> index(static_cast<std::size_t>(m.n_nodes), -1);
  for (const auto& [key, entry] : faces) {
    if (entry.first != 1) continue;
    for (int k = 0; k < 3; ++k) {
      int32_t& id = index[entry.second[k]];
      if (id < 0) id = static_cast<int32_t>(s.node.size()), s.node.push_back(entry.second[k]);
      s.g.triangles.push_back(static_cast<uint32_t>(id));
    }
    s.face_tet.push_back(entry.second[3]);
  }
  for (int32_t n : s.node)
    for (int d = 0; d < 3; ++d) s.g.ghost_vertices.push_back(static_cast<float>(m.rest[3 * static_cast<std::size_t>(n) + d]));
  return s;
}

std::vector<float> surface_positions(const Model& m, const Surface& s, const std::vector<double>& u) {
  std::vector<float> v;
  v.reserve(3 * s.node.size());
  for (int32_t n : s.node)
    for (int d = 0; d < 3; ++d) {
      const std::size_t i = 3 * static_cast<std::size_t>(n) + d;
      v.push_back(static_cast<float>(m.rest[i] + u[i]));
    }
  return v;
}

// the colour field of one frame; returns its largest value (the 99th percentile for stress)
double frame_field(const Model& m, const Surface& s, const std::vector<double>& u, const std::string& field, RenderOptions& o) {
  double top = 0;
  if (field == "displacement") {
    o.color = ColorBy::VertexValue;
    o.vertex_value.clear();
    for (int32_t n : s.node) {
      const double* d = &u[3 * static_cast<std::size_t>(n)];
      const double v = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      o.vertex_value.push_back(static_cast<float>(v));
      top = std::max(top, v);
    }
  } else if (field == "von_mises") {
    State st = m.make_state();
    st.u = u;
    std::vector<double> stress, strain;
    element_stress_strain(m, st, stress, strain);
    o.color = ColorBy::TriangleValue;
    o.triangle_value.clear();
    for (int32_t e : s.face_tet) {
      const double* q = &stress[6 * static_cast<std::size_t>(e)];
      const double vm = std::sqrt(0.5 * ((q[0] - q[1]) * (q[0] - q[1]) + (q[1] - q[2]) * (q[1] - q[2]) + (q[2] - q[0]) * (q[2] - q[0])) +
                                  3 * (q[3] * q[3] + q[4] * q[4] + q[5] * q[5]));
      o.triangle_value.push_back(static_cast<float>(vm));
    }
    // the colour range ends at the 99th percentile: a few elements at a fixed boundary would
    // otherwise leave the rest of the picture in the map's darkest tenth
    std::vector<float> sorted;
    for (float v : o.triangle_value)
      if (std::isfinite(v)) sorted.push_back(v);
    if (!sorted.empty()) {
      std::sort(sorted.begin(), sorted.end());
      top = sorted[static_cast<std::size_t>(0.99 * static_cast<double>(sorted.size() - 1))];
    }
  } else if (field == "region") {
    o.color = ColorBy::Region;
    o.triangle_region.clear();
    for (int32_t e : s.face_tet) o.triangle_region.push_back(m.region[static_cast<std::size_t>(e)]);
  } else if (field == "none") {
    o.color = ColorBy::Plain;
  } else {
    throw InputError("--color " + field + ": not one of displacement, von_mises, region, none");
  }
  return top;
}

}  // namespace

RenderReport render_result(const std::string& dir, const std::string& out, ResultPicture pic) {
  const std::string result_path = (fs::path(dir) / "result.json").string();
  std::ifstream rj(result_path);
  if (!rj) throw InputError(result_path + ": not found (render takes the output folder of tendril run)");
  nlohmann::json result;
  try {
    result = nlohmann::json::parse(rj);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(result_path + ": not valid JSON: " + e.what());
  }
  if (!result.contains("scene") || !result["scene"].is_string())
    throw InputError(result_path + ": has no \"scene\" (the scene file the run solved)");
  const std::string scene_path = result["scene"].get<std::string>();
  std::error_code ec;
  if (!fs::is_regular_file(scene_path, ec))
    throw InputError(result_path + ": its scene " + scene_path + " is not there (moved, or a relative path from another "
                     "folder: run render from the folder the run was started in); render needs it for the mesh");
  const auto model = build_model(load_scene(scene_path));
  const Model& m = *model;

  // the frames' displacements: the run's answer, or every step of the series
  std::vector<std::vector<double>> frames;
  if (pic.sequence) {
    for (const std::string& f : pvd_files((fs::path(dir) / "steps.pvd").string())) {
      frames.push_back(read_vtu_point_array(f, "displacement", 3));
      if (frames.back().size() != m.rest.size())
        throw InputError(f + ": " + std::to_string(frames.back().size() / 3) + " points for a mesh of " +
                         std::to_string(m.n_nodes) + " nodes (was the scene's mesh changed after the run?)");
    }
  } else {
    frames.push_back(read_displacements((fs::path(dir) / "displacements.csv").string(), m.n_nodes));
  }

  Surface s = boundary(m);
  std::array<double, 3> lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  auto grow = [&](const std::vector<float>& v) {
    for (std::size_t i = 0; i < v.size(); ++i) lo[i % 3] = std::min(lo[i % 3], double(v[i])), hi[i % 3] = std::max(hi[i % 3], double(v[i]));
  };
  std::vector<std::vector<float>> positions;
  for (const auto& u : frames) positions.push_back(surface_positions(m, s, u)), grow(positions.back());
  if (pic.options.ghost) grow(s.g.ghost_vertices);
  else s.g.ghost_vertices.clear();
  const double size = std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
  s.g.vertices = positions.front();

  // cables along their mapped points (first frame), goals of an inverse run's effectors
  auto cable_paths = [&](const std::vector<double>& u) {
    std::vector<double> x(m.rest);
    for (std::size_t i = 0; i < x.size(); ++i) x[i] += u[i];
    std::vector<std::vector<std::array<float, 4>>> paths;
    for (const ActuatorModel& a : m.constraints.actuators) {
      if (a.type != ActuatorType::Cable) continue;
      std::vector<std::array<float, 4>> path;
      const float r = static_cast<float>(0.005 * size);
      if (a.has_pull_point) path.push_back({float(a.pull_point[0]), float(a.pull_point[1]), float(a.pull_point[2]), r});
      for (const MappedPoint& p : a.points) {
        const auto q = mapped(m, x, p);
        path.push_back({float(q[0]), float(q[1]), float(q[2]), r});
      }
      if (path.size() >= 2) paths.push_back(path);
    }
    return paths;
  };
  std::string units;
  try {  // a hand-edited result.json: wrong types are bad input, not an internal error
    if (result.contains("effectors") && result["effectors"].is_array() && result.value("task", "") == "inverse")
      for (const auto& e : result["effectors"])
        if (e.contains("goal") && e["goal"].is_array() && e["goal"].size() == 3)
          s.g.spheres.push_back({e["goal"][0].get<float>(), e["goal"][1].get<float>(), e["goal"][2].get<float>(),
                                 static_cast<float>(0.012 * size)});
    units = result.value("units", "");
    // the obstacles where the run left them (result.json's contact block gives their translation)
    const auto& obstacles = m.constraints.contact.obstacles;
    const std::array<double, 3> centre{0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])};
    for (std::size_t o = 0; o < obstacles.size(); ++o) {
      if (obstacles[o].self) continue;  // contact.self: the body's own surface, drawn as the body
      kernels::ObstacleGeometry g = obstacles[o].geometry;
      if (result.contains("contact") && result["contact"].contains("obstacles") && result["contact"]["obstacles"].is_array() &&
          o < result["contact"]["obstacles"].size()) {
        const auto& t = result["contact"]["obstacles"][o]["translation"];
        for (int k = 0; k < 3; ++k) g.c[k] += t.at(k).get<double>();
      }
      if (obstacles[o].mesh)
        obstacle_mesh(*obstacles[o].mesh, {g.c[0], g.c[1], g.c[2]}, s.g.obstacle_vertices, s.g.obstacle_triangles);
      else
        obstacle_mesh(g, centre, 0.6 * size, s.g.obstacle_vertices, s.g.obstacle_triangles);
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(result_path + ": " + e.what());
  }

  RenderOptions& o = pic.options;
  o.camera = pic.has_camera ? pic.camera : preset_camera(pic.view, lo, hi, double(o.width) / o.height);
  const std::string length_unit = units == "mm-kg-s" ? "MM" : units == "SI" ? "M" : "";
  const std::string stress_unit = units == "mm-kg-s" ? "KPA" : units == "SI" ? "PA" : "";
  auto with_unit = [](const std::string& name, const std::string& unit) { return unit.empty() ? name : name + " (" + unit + ")"; };
  o.legend = pic.field == "displacement" ? with_unit("DISPLACEMENT", length_unit)
             : pic.field == "von_mises"  ? with_unit("VON MISES", stress_unit)
                                         : "";
  // one colour range for every frame
  o.value_min = 0, o.value_max = 0;
  for (const auto& u : frames) o.value_max = std::max(o.value_max, frame_field(m, s, u, pic.field, o));
  if (o.title.empty()) o.title = fs::path(scene_path).stem().string();

  RenderReport rep;
  // one BVH for the sequence: each frame refits the surface and the cables, which move with it
  s.g.tubes = cable_paths(frames.front());
  Renderer r(s.g);
  rep.build_seconds = r.build_seconds();
  const std::string stem = (fs::path(out).parent_path() / fs::path(out).stem()).string();
  std::vector<Image> images;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    if (k > 0) {
      const auto tubes = cable_paths(frames[k]);
      r.update_vertices(positions[k], &tubes);
      rep.refit_seconds += r.refit_seconds();
    }
    frame_field(m, s, frames[k], pic.field, o);
    const auto t0 = std::chrono::steady_clock::now();
    Image img = r.render(o);
    rep.render_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::string file = out;
    if (pic.sequence) {
      char num[16];
      std::snprintf(num, sizeof num, "_%04zu.png", k + 1);
      file = stem + num;
    }
    write_png(file, img);
    rep.files.push_back(file);
    if (pic.gif) images.push_back(std::move(img));
  }
  rep.frames = static_cast<int>(frames.size());
  if (pic.gif) {
    write_gif(stem + ".gif", images, pic.gif_delay_cs);
    rep.files.push_back(stem + ".gif");
  }
  return rep;
}

}  // namespace tendril::render
