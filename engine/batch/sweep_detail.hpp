#pragma once
// Internal to engine/batch/: the parts of `tendril sweep` (sweep.cpp, the driver: ranks, resume,
// merge, outputs) that the sweep kinds share. Each kind builds a Plan in its own file
// (sweep_workspace.cpp, sweep_reachability.cpp, sweep_design.cpp); the result rows and their
// columns are in sweep_rows.cpp, the durable store (appends, fingerprints, the folder lock) in
// sweep_store.cpp, the scatter plots in sweep_scatter.cpp.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "engine/batch/batch.hpp"
#include "engine/batch/sweep.hpp"
#include "engine/scene/scene_def.hpp"

namespace tendril::sweep_detail {

namespace fs = std::filesystem;

using Row = std::string;
using Sink = std::function<void(int chain, const std::vector<Row>& rows)>;

// What a sweep kind hands the shared driver (resume, ranks, durable appends, merge).
struct Plan {
  std::string header;
  int n_samples = 0;
  std::vector<std::vector<int>> chains;
  /// runs every chain c with !skip[c]; sink(c, rows) is called serialized, once per chain
  std::function<void(const std::vector<char>& skip, const Sink& sink)> run;
  /// runs each sample alone from rest (the cold-start check): iterations and convergence
  std::function<std::vector<std::pair<int, bool>>(const std::vector<int>& samples)> run_cold;
  nlohmann::json info;  ///< kind-specific entries of sweep.json
};

// ---- rows and columns (sweep_rows.cpp) ----
/// A number as written in results.csv (%.17g: it reads back exactly).
std::string fmt_num(double v);
/// The header columns of the effectors, actuators and sensors (in constraint order).
std::string constraint_columns(const SceneDef& s);
/// The values of those columns from a sample.
void add_constraint_values(std::string& s, const ConstraintSample& last);
/// energy, converged, iterations, residual, qp of a sample.
void add_tail(std::string& s, const BatchResult& r);
/// The comma-separated fields of a line.
std::vector<std::string> split(const std::string& line);
/// A column's index by name in a header (-1 when absent).
int column(const std::vector<std::string>& header, const std::string& name);
/// The merged rows as typed values, parsed once for the outputs that summarize a sweep (the
/// iteration histogram, the reached count, the scatter plots, the designs): every field as a
/// double the way strtod reads it (a number exactly as %.17g wrote it; 0 for the qp column's text),
/// with the count of fields the row has, so a short or malformed row is seen as one.
struct ResultTable {
  struct Record {
    int id = 0;
    int fields = 0;          ///< fields the row has (a complete row has one per column)
    std::vector<double> v;   ///< per field
  };
  std::vector<std::string> columns;
  std::vector<Record> records;  ///< in sample order
  /// A column's index by name (-1 when absent).
  int column(const std::string& name) const;
  bool complete(const Record& r) const { return r.fields == int(columns.size()); }
  bool has(const Record& r, int c) const { return c >= 0 && c < r.fields; }
  /// A 0/1 column (converged, reached, ...) that holds 1 in this row.
  bool flag(const Record& r, int c) const { return has(r, c) && r.v[c] == 1; }
};
ResultTable result_table(const std::string& header, const std::map<int, Row>& rows);

/// Up to n samples for the cold-start check, fixed by the chains alone.
std::vector<int> cold_samples(const std::vector<std::vector<int>>& chains, int n);
/// Each sample run alone from rest: its iterations and convergence.
std::vector<std::pair<int, bool>> cold_runs(const Model& m, const BatchRequest& base, const std::vector<int>& samples);

// ---- the durable store (sweep_store.cpp) ----
std::string read_text(const fs::path& p);
/// Appends complete lines and makes them durable (fsync) before returning.
void append_durable(const fs::path& p, const std::string& lines);
/// FNV-1a, 64 bits: a content hash that stays the same across builds and platforms.
uint64_t fnv1a(const std::string& text, uint64_t h = 14695981039346656037ull);
std::string hex64(uint64_t v);
/// The files a scene reads besides itself (mesh, cavity surfaces), with their roles for messages.
std::vector<std::pair<std::string, std::string>> input_files(const SceneDef& s);

// One writer per sweep folder: an advisory lock (flock) on DIR/sweep.lock, which holds the owner's
// pid and host. The kernel drops the lock when its process ends, kill -9 included, so a lock file
// whose lock nobody holds is stale and is taken over. The file is removed when the sweep ends;
// after locking, the path is checked to still name the locked file (another writer may have
// removed it in between), else locking starts again.
class SweepLock {
 public:
  explicit SweepLock(const fs::path& dir);
  ~SweepLock();
  SweepLock(const SweepLock&) = delete;
  SweepLock& operator=(const SweepLock&) = delete;
  /// the owner line of a stale lock file taken over ("" if there was none)
  const std::string& stale() const { return stale_; }

 private:
  fs::path path_;
  int fd_ = -1;
  std::string stale_;
};

// ---- the sweep kinds ----
Plan workspace_plan(const SceneDef& scene);     ///< sweep_workspace.cpp
Plan reachability_plan(const SceneDef& scene);  ///< sweep_reachability.cpp
Plan design_plan(const SceneDef& scene);        ///< sweep_design.cpp
/// designs.csv, the design curves and the design goal, from the merged results (sweep_design.cpp).
void design_outputs(const SceneDef& scene, const fs::path& dir, const ResultTable& table, nlohmann::json& j);
/// Scatter plots of the first effector's positions in three projections (sweep_scatter.cpp).
void scatter_outputs(const SceneDef& scene, const fs::path& dir, const ResultTable& table, const std::string& prefix,
                     const std::string& color_column, const std::string& color_label, const std::string& what);

}  // namespace tendril::sweep_detail
