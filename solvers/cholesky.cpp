#include "solvers/cholesky.hpp"

#include "solvers/supernodal.hpp"

#include <cholmod.h>
#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <utility>
#include <vector>

namespace tendril::solvers {

static_assert(sizeof(int32_t) == sizeof(int), "CHOLMOD_INT indices are int");

namespace {

// Supernodal once flops / nnz(L) (the mean column count of L weighted by itself, i.e. the
// typical frontal width) reaches this. bench/bench_cholesky.cpp, 2-core AMD EPYC (Zen,
// OpenBLAS 0.3.21 Haswell kernels), 1 BLAS thread, CHOLMOD OpenMP off, AMD ordering,
// factorize + 1 solve, CPU time supernodal vs simplicial:
//   beams nx x 3 x 3 nodes, ratio 42-43:     0.88 vs 0.72 ms (675 DOFs), 4.8 vs 3.3 ms (2.7k),
//                                            19.9 vs 13.5 ms (10.8k): simplicial 1.2-1.5x faster
//   cube 4^3 (192 DOFs), ratio 50:           0.20 vs 0.24 ms: supernodal 1.15x faster
//   beams nx x 5 x 5, ratio 119-125:         4.4 vs 11.4 ms (1.9k), 145 vs 215 ms (30k)
//   cubes 6^3..16^3, ratio 109-980:          1.1 vs 3.1 ms ... 0.45 vs 5.2 s (12k): 2.7-12x
// Nothing else (size, flops) separated the two. With CHOLMOD's OpenMP on (4 threads fixed at
// its compile time) the break-even moves to a ratio of about 120: see set_cholmod_openmp.
// With the relaxed amalgamation below for small fronts, the Trunk (ratio 42) factors faster
// supernodal (1.18 ms vs 1.32 simplicial) and its 11-column compliance solves use BLAS: the
// threshold sits at 40, keeping the Finger (31) simplicial.
constexpr double kSupernodalMinFlopsPerEntry = 40;

// Tendril's own supernodal factor (Native) below this many flops (sum of squared column counts)
// and CHOLMOD above. bench_factorization's crossover family (2026-12-22, 2-core AMD EPYC, one
// run, 1 core, METIS both, tangents of the clamped boxes), factorize time CHOLMOD supernodal /
// native: cubes 1.2e8 flops 1.44, 5.5e8 1.20, 1.4e9 1.10, 2.9e9 1.01, 6.0e9 0.97, 1.5e10 0.90;
// beams (robot-like, 40x8x8 .. 80x12x12 cells) 7.9e8 1.24, 3.5e9 1.08, 1.15e10 0.99. Parity is
// near 3.5e9 for cubes and 1e10 for beams; flops per factor entry (about 750 for both at
// parity) does not separate them, so the rule is one flop count between the two. The native
// solves are faster at every size (1.2-1.4x), and native scales across TBB workers (no BLAS
// calls, which the pthread OpenBLAS serializes). The bundled robots (Finger 3.6e5 .. Diamond
// 1.2e7) factor 2.2-3.3x faster native than CHOLMOD's best kind.
constexpr double kNativeMaxFlops = 4e9;

// Small fronts (robot-sized meshes) get coarser supernodes than CHOLMOD's default relaxed
// amalgamation (nrelax 4/16/48, zrelax .8/.1/.05): bench_factorization's scratch study on the
// Diamond (4,710 DOFs) gave 6.55 ms default supernodal, 5.00 ms simplicial, 3.38 ms with
// nrelax 16/64/192, zrelax .8/.3/.15 (131 supernodes of 36 columns instead of 373 of 12.6);
// Trunk 2.28 -> 1.18 ms. It hurts large fronts (30k-DOF box: +7%), hence the ratio bound.
constexpr double kRelaxBelowFlopsPerEntry = 200;

struct Common {
  cholmod_common c;
  Common() {
    cholmod_start(&c);
    c.print = 0;
    c.final_ll = 1;
  }
  ~Common() { cholmod_finish(&c); }
  Common(const Common&) = delete;
  Common& operator=(const Common&) = delete;
};

cholmod_sparse sparse_view(const CscPattern& pattern, const double* values, int stype) {
  cholmod_sparse a{};
  a.nrow = a.ncol = static_cast<std::size_t>(pattern.n);
  a.nzmax = pattern.nnz();
  a.p = const_cast<int32_t*>(pattern.colptr.data());
  a.i = const_cast<int32_t*>(pattern.rowind.data());
  a.x = const_cast<double*>(values);
  a.stype = stype;
  a.itype = CHOLMOD_INT;
  a.xtype = values ? CHOLMOD_REAL : CHOLMOD_PATTERN;
  a.dtype = CHOLMOD_DOUBLE;
  a.sorted = 1;
  a.packed = 1;
  return a;
}

cholmod_dense dense_view(const double* x, int32_t n, int nrhs) {
  cholmod_dense d{};
  d.nrow = d.d = static_cast<std::size_t>(n);
  d.ncol = static_cast<std::size_t>(nrhs);
  d.nzmax = d.nrow * d.ncol;
  d.x = const_cast<double*>(x);
  d.xtype = CHOLMOD_REAL;
  d.dtype = CHOLMOD_DOUBLE;
  return d;
}

int cholmod_ordering(Ordering o) {
  switch (o) {
    case Ordering::Amd: return CHOLMOD_AMD;
    case Ordering::Metis: return CHOLMOD_METIS;
    case Ordering::Natural: return CHOLMOD_NATURAL;
    case Ordering::Auto: break;
  }
  return -1;
}

Ordering resolved_ordering(int cholmod_ordering_used) {
  switch (cholmod_ordering_used) {
    case CHOLMOD_AMD: return Ordering::Amd;
    case CHOLMOD_METIS: return Ordering::Metis;
    case CHOLMOD_NATURAL:
    case CHOLMOD_POSTORDERED: return Ordering::Natural;
    default: return Ordering::Auto;
  }
}

// A fill-reducing ordering (postordered) and the statistics of its LL^T.
struct OrderingAnalysis {
  std::vector<int32_t> perm;  // perm[k] = original index of row/column k of P A P^T
  Ordering ordering = Ordering::Auto;
  double nnz_factor = 0, flops = 0;
};

OrderingAnalysis analyze_ordering(const CscPattern& pattern, Ordering ordering) {
  validate_pattern(pattern);
  Common common;
  common.c.supernodal = CHOLMOD_SIMPLICIAL;
  if (ordering != Ordering::Auto) {
    common.c.nmethods = 1;
    common.c.method[0].ordering = cholmod_ordering(ordering);
  }
  cholmod_sparse a = sparse_view(pattern, nullptr, 1);
  cholmod_factor* l = cholmod_analyze(&a, &common.c);
  if (!l) throw std::runtime_error("cholmod_analyze failed (status " + std::to_string(common.c.status) + ")");
  OrderingAnalysis out;
  const auto* perm = static_cast<const int32_t*>(l->Perm);
  const auto* count = static_cast<const int32_t*>(l->ColCount);
  out.perm.assign(perm, perm + pattern.n);
  out.ordering = resolved_ordering(l->ordering);
  for (int32_t j = 0; j < pattern.n; ++j) {
    const double c = count[j];
    out.nnz_factor += c;
    out.flops += c * c;
  }
  cholmod_free_factor(&l, &common.c);
  return out;
}

}  // namespace

class CholeskySymbolic {
 public:
  CholeskySymbolic(const CscPattern& pattern, const CholeskyOptions& options);
  ~CholeskySymbolic() { cholmod_free_factor(&factor, &common.c); }
  CholeskySymbolic(const CholeskySymbolic&) = delete;
  CholeskySymbolic& operator=(const CholeskySymbolic&) = delete;

  FactorStats stats;
  std::vector<int32_t> perm;     // perm[k] = original index of row/column k of P A P^T
  CscPattern permuted;           // upper (simplicial) or lower (supernodal) triangle of P A P^T
  std::vector<int32_t> scatter;  // index into A's values -> index into permuted's values
  int stype = 1;
  Common common;                 // used by the constructor and destructor only
  cholmod_factor* factor = nullptr;  // symbolic, CHOLMOD_NATURAL ordering of P A P^T (not Native)
  detail::SupernodalPlan plan;       // Native only
};

CholeskySymbolic::CholeskySymbolic(const CscPattern& pattern, const CholeskyOptions& options) {
  OrderingAnalysis ord = analyze_ordering(pattern, options.ordering);
  perm = std::move(ord.perm);
  stats.ordering = ord.ordering;
  stats.nnz_factor = ord.nnz_factor;
  stats.flops = ord.flops;
  stats.kind = options.kind == FactorKind::Auto ? choose_factor_kind(ord.flops, ord.nnz_factor) : options.kind;

  // Supernodal and Native take the lower triangle without a copy, simplicial the upper one.
  const bool native = stats.kind == FactorKind::Native;
  const bool lower = stats.kind == FactorKind::Supernodal || native;
  stype = lower ? -1 : 1;
  const int32_t n = pattern.n;
  std::vector<int32_t> iperm(n);
  for (int32_t k = 0; k < n; ++k) iperm[perm[k]] = k;

  const std::size_t nnz = pattern.nnz();
  std::vector<int32_t> row(nnz), col(nnz);
  permuted.n = n;
  permuted.colptr.assign(n + 1, 0);
  for (int32_t j = 0; j < n; ++j)
    for (int32_t p = pattern.colptr[j]; p < pattern.colptr[j + 1]; ++p) {
      const int32_t a = iperm[pattern.rowind[p]], b = iperm[j];
      row[p] = lower ? std::max(a, b) : std::min(a, b);
      col[p] = lower ? std::min(a, b) : std::max(a, b);
      ++permuted.colptr[col[p] + 1];
    }
  std::partial_sum(permuted.colptr.begin(), permuted.colptr.end(), permuted.colptr.begin());
  std::vector<int32_t> order(nnz);
  {
    std::vector<int32_t> next(permuted.colptr.begin(), permuted.colptr.end() - 1);
    for (std::size_t p = 0; p < nnz; ++p) order[next[col[p]]++] = static_cast<int32_t>(p);
  }
  permuted.rowind.resize(nnz);
  scatter.resize(nnz);
  for (int32_t j = 0; j < n; ++j) {
    auto first = order.begin() + permuted.colptr[j], last = order.begin() + permuted.colptr[j + 1];
    std::sort(first, last, [&](int32_t x, int32_t y) { return row[x] < row[y]; });
    for (auto it = first; it != last; ++it) {
      const auto q = static_cast<int32_t>(it - order.begin());
      permuted.rowind[q] = row[*it];
      scatter[*it] = q;
    }
  }

  common.c.nmethods = 1;
  common.c.method[0].ordering = CHOLMOD_NATURAL;
  common.c.postorder = 0;  // perm is already postordered; keep L->ordering == CHOLMOD_NATURAL
  common.c.supernodal = lower ? CHOLMOD_SUPERNODAL : CHOLMOD_SIMPLICIAL;
  if (stats.kind == FactorKind::Supernodal && stats.flops < kRelaxBelowFlopsPerEntry * stats.nnz_factor) {
    common.c.nrelax[0] = 16, common.c.nrelax[1] = 64, common.c.nrelax[2] = 192;
    common.c.zrelax[0] = 0.8, common.c.zrelax[1] = 0.3, common.c.zrelax[2] = 0.15;
  }
  cholmod_sparse a = sparse_view(permuted, nullptr, stype);
  factor = cholmod_analyze(&a, &common.c);
  if (!factor || factor->ordering != CHOLMOD_NATURAL || bool(factor->is_super) != lower)
    throw std::runtime_error("cholmod_analyze of the permuted pattern failed");
  if (native) {  // keep CHOLMOD's supernodal structure only
    plan = detail::make_supernodal_plan(static_cast<int32_t>(factor->nsuper), static_cast<const int32_t*>(factor->super),
                                        static_cast<const int32_t*>(factor->pi), static_cast<const int32_t*>(factor->s),
                                        permuted, scatter);
    cholmod_free_factor(&factor, &common.c);
  }
}

const char* factor_kind_name(FactorKind kind) {
  switch (kind) {
    case FactorKind::Supernodal: return "supernodal";
    case FactorKind::Simplicial: return "simplicial";
    case FactorKind::Native: return "native";
    case FactorKind::Auto: break;
  }
  return "auto";
}

FactorKind parse_factor_kind(const std::string& name) {
  for (FactorKind k : {FactorKind::Auto, FactorKind::Supernodal, FactorKind::Simplicial, FactorKind::Native})
    if (name == factor_kind_name(k)) return k;
  throw std::invalid_argument("unknown factorization kind '" + name + "'");
}

const char* ordering_name(Ordering o) {
  switch (o) {
    case Ordering::Amd: return "amd";
    case Ordering::Metis: return "metis";
    case Ordering::Natural: return "natural";
    case Ordering::Auto: break;
  }
  return "auto";
}

Ordering parse_ordering(const std::string& name) {
  for (Ordering o : {Ordering::Auto, Ordering::Amd, Ordering::Metis, Ordering::Natural})
    if (name == ordering_name(o)) return o;
  throw std::invalid_argument("unknown ordering '" + name + "'");
}

FactorKind choose_factor_kind(double flops, double nnz_factor) {
  if (flops < kNativeMaxFlops) return FactorKind::Native;
  return flops >= kSupernodalMinFlopsPerEntry * nnz_factor ? FactorKind::Supernodal : FactorKind::Simplicial;
}

FactorKind choose_factor_kind(const CscPattern& pattern) {
  const OrderingAnalysis ord = analyze_ordering(pattern, Ordering::Amd);
  return choose_factor_kind(ord.flops, ord.nnz_factor);
}

std::shared_ptr<const CholeskySymbolic> analyze_cholesky(const CscPattern& pattern,
                                                         const CholeskyOptions& options) {
  return std::make_shared<const CholeskySymbolic>(pattern, options);
}

FactorStats factor_stats(const CholeskySymbolic& symbolic) { return symbolic.stats; }

struct CholeskyFactor::Impl {
  // CHOLMOD's solve workspaces for one right-hand-side count.
  struct SolveWork {
    int nrhs = 0;
    cholmod_dense* y = nullptr;
    cholmod_dense* e = nullptr;
  };

  std::shared_ptr<const CholeskySymbolic> symbolic;
  Common common;
  cholmod_factor* factor = nullptr;
  std::vector<double> values;   // P A P^T in symbolic->permuted's layout
  mutable detail::AlignedVector w1, w2;
  mutable std::vector<SolveWork> work;
  bool valid = false;
  int32_t failed = -1;

  // Native: the factor's panels and the update / solve workspace.
  detail::AlignedVector lx;
  mutable detail::AlignedVector work_native;
  bool native = false;

  explicit Impl(std::shared_ptr<const CholeskySymbolic> s) : symbolic(std::move(s)) {
    native = symbolic->stats.kind == FactorKind::Native;
    if (native) {
      lx.resize(static_cast<std::size_t>(symbolic->plan.xsize()));
      work_native.resize(std::max<std::size_t>(symbolic->plan.factor_work(), symbolic->plan.max_below));
      return;
    }
    factor = cholmod_copy_factor(symbolic->factor, &common.c);
    if (!factor) throw std::runtime_error("cholmod_copy_factor failed");
    values.resize(symbolic->scatter.size());
  }

  double* native_work(int nrhs) const {
    const std::size_t size = symbolic->plan.max_below * static_cast<std::size_t>(nrhs);
    if (work_native.size() < size) work_native.resize(size);
    return work_native.data();
  }

  void check_valid() const {
    if (!valid) throw std::logic_error("CholeskyFactor: solve without a valid factorization");
  }
  ~Impl() {
    for (SolveWork& w : work) {
      cholmod_free_dense(&w.y, &common.c);
      cholmod_free_dense(&w.e, &common.c);
    }
    cholmod_free_factor(&factor, &common.c);
  }

  int32_t n() const { return symbolic->permuted.n; }

  SolveWork& work_for(int nrhs) const {
    for (SolveWork& w : work)
      if (w.nrhs == nrhs) return w;
    work.push_back({nrhs, nullptr, nullptr});
    return work.back();
  }

  double* buffer(detail::AlignedVector& w, int nrhs) const {
    const std::size_t size = static_cast<std::size_t>(n()) * static_cast<std::size_t>(nrhs);
    if (w.size() < size) w.resize(size);
    return w.data();
  }

  // x = solve of system sys with b, both in the permuted ordering (b and x distinct).
  void cholmod_solve_permuted(int sys, const double* b, double* x, int nrhs) const {
    if (!valid) throw std::logic_error("CholeskyFactor: solve without a valid factorization");
    cholmod_dense bv = dense_view(b, n(), nrhs), xv = dense_view(x, n(), nrhs);
    cholmod_dense* xp = &xv;
    SolveWork& w = work_for(nrhs);
    auto* common_c = const_cast<cholmod_common*>(&common.c);
    if (!cholmod_solve2(sys, factor, &bv, nullptr, &xp, nullptr, &w.y, &w.e, common_c) || xp != &xv)
      throw std::runtime_error("cholmod_solve2 failed (status " + std::to_string(common.c.status) + ")");
  }

  void permute(const double* b, double* pb, int nrhs) const {
    const int32_t m = n();
    const int32_t* perm = symbolic->perm.data();
    for (int c = 0; c < nrhs; ++c, b += m, pb += m)
      for (int32_t k = 0; k < m; ++k) pb[k] = b[perm[k]];
  }

  void unpermute(const double* pb, double* b, int nrhs) const {
    const int32_t m = n();
    const int32_t* perm = symbolic->perm.data();
    for (int c = 0; c < nrhs; ++c, b += m, pb += m)
      for (int32_t k = 0; k < m; ++k) b[perm[k]] = pb[k];
  }
};

CholeskyFactor::CholeskyFactor(std::shared_ptr<const CholeskySymbolic> symbolic)
    : impl_(std::make_unique<Impl>(std::move(symbolic))) {}
CholeskyFactor::~CholeskyFactor() = default;
CholeskyFactor::CholeskyFactor(CholeskyFactor&&) noexcept = default;
CholeskyFactor& CholeskyFactor::operator=(CholeskyFactor&&) noexcept = default;

bool CholeskyFactor::factorize(const SymCsc& a) {
  Impl& m = *impl_;
  const CholeskySymbolic& s = *m.symbolic;
  if (!a.pattern || a.pattern->n != s.permuted.n || a.pattern->nnz() != s.scatter.size())
    throw std::invalid_argument("CholeskyFactor::factorize: pattern differs from the analysed one");
  m.valid = false;
  m.failed = -1;
  if (m.native) {
    const int32_t minor = detail::supernodal_factorize(s.plan, a.values, m.lx.data(), m.work_native.data());
    if (minor >= 0) {
      m.failed = s.perm[minor];
      return false;
    }
    m.valid = true;
    return true;
  }
  const std::size_t nnz = s.scatter.size();
  for (std::size_t p = 0; p < nnz; ++p) m.values[s.scatter[p]] = a.values[p];
  cholmod_sparse av = sparse_view(s.permuted, m.values.data(), s.stype);
  const int ok = cholmod_factorize(&av, m.factor, &m.common.c);
  if (m.common.c.status == CHOLMOD_NOT_POSDEF) {
    const auto minor = static_cast<int32_t>(m.factor->minor);
    m.failed = minor < s.permuted.n ? s.perm[minor] : -1;
    return false;
  }
  if (!ok || m.common.c.status != CHOLMOD_OK || !m.factor->is_ll)
    throw std::runtime_error("cholmod_factorize failed (status " + std::to_string(m.common.c.status) + ")");
  m.valid = true;
  return true;
}

int32_t CholeskyFactor::failed_column() const { return impl_->failed; }
bool CholeskyFactor::valid() const { return impl_->valid; }
double CholeskyFactor::rcond() const {
  const Impl& m = *impl_;
  if (!m.valid) return 0.0;
  if (m.native) {  // CHOLMOD's estimate for an LL^T factor: (min/max of diag(L))^2
    double lo = 0, hi = 0;
    detail::supernodal_diagonal_range(m.symbolic->plan, m.lx.data(), lo, hi);
    return hi > 0 ? (lo / hi) * (lo / hi) : 0.0;
  }
  return cholmod_rcond(m.factor, const_cast<cholmod_common*>(&m.common.c));
}

void CholeskyFactor::solve(const double* b, double* x, int nrhs) const {
  const Impl& m = *impl_;
  if (nrhs <= 0 || m.n() == 0) return;
  double* pb = m.buffer(m.w1, nrhs);
  if (m.native) {
    m.check_valid();
    m.permute(b, pb, nrhs);
    double* work = m.native_work(nrhs);
    detail::supernodal_forward(m.symbolic->plan, m.lx.data(), pb, nrhs, work);
    detail::supernodal_backward(m.symbolic->plan, m.lx.data(), pb, nrhs, work);
    m.unpermute(pb, x, nrhs);
    return;
  }
  double* px = m.buffer(m.w2, nrhs);
  m.permute(b, pb, nrhs);
  m.cholmod_solve_permuted(CHOLMOD_A, pb, px, nrhs);
  m.unpermute(px, x, nrhs);
}

void CholeskyFactor::solve_forward(const double* b, double* y, int nrhs) const {
  const Impl& m = *impl_;
  if (nrhs <= 0 || m.n() == 0) return;
  double* pb = m.buffer(m.w1, nrhs);
  m.permute(b, pb, nrhs);
  if (m.native) {
    m.check_valid();
    detail::supernodal_forward(m.symbolic->plan, m.lx.data(), pb, nrhs, m.native_work(nrhs));
    std::copy(pb, pb + static_cast<std::size_t>(m.n()) * static_cast<std::size_t>(nrhs), y);
    return;
  }
  m.cholmod_solve_permuted(CHOLMOD_L, pb, y, nrhs);
}

void CholeskyFactor::solve_backward(const double* y, double* x, int nrhs) const {
  const Impl& m = *impl_;
  if (nrhs <= 0 || m.n() == 0) return;
  double* px = m.buffer(m.w2, nrhs);
  if (m.native) {
    m.check_valid();
    std::copy(y, y + static_cast<std::size_t>(m.n()) * static_cast<std::size_t>(nrhs), px);
    detail::supernodal_backward(m.symbolic->plan, m.lx.data(), px, nrhs, m.native_work(nrhs));
    m.unpermute(px, x, nrhs);
    return;
  }
  m.cholmod_solve_permuted(CHOLMOD_Lt, y, px, nrhs);
  m.unpermute(px, x, nrhs);
}

int32_t CholeskyFactor::n() const { return impl_->n(); }
const CholeskySymbolic& CholeskyFactor::symbolic() const { return *impl_->symbolic; }
std::size_t CholeskyFactor::cholmod_allocations() const { return impl_->native ? 0 : impl_->common.c.malloc_count; }

std::string blas_description() {
  std::string out;
  using config_fn = char* (*)();
  if (auto config = reinterpret_cast<config_fn>(dlsym(RTLD_DEFAULT, "openblas_get_config"))) {
    out = config();
    if (auto core = reinterpret_cast<config_fn>(dlsym(RTLD_DEFAULT, "openblas_get_corename")))
      out += std::string(" core ") + core();
    using threads_fn = int (*)();
    if (auto threads = reinterpret_cast<threads_fn>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads")))
      out += ", " + std::to_string(threads()) + " threads";
  } else {
    out = "reference/unknown BLAS";
  }
  Dl_info info{};
  if (void* dgemm = dlsym(RTLD_DEFAULT, "dgemm_"); dgemm && dladdr(dgemm, &info) && info.dli_fname) {
    out += std::string(" (dgemm_ from ") + info.dli_fname;
    if (char* real = realpath(info.dli_fname, nullptr)) {
      if (std::string(real) != info.dli_fname) out += std::string(" -> ") + real;
      std::free(real);
    }
    out += ")";
  }
  return out;
}

void set_blas_threads(int n) {
  using set_fn = void (*)(int);
  for (const char* name : {"openblas_set_num_threads", "goto_set_num_threads"})
    if (auto set = reinterpret_cast<set_fn>(dlsym(RTLD_DEFAULT, name))) {
      set(n);
      return;
    }
}

void set_cholmod_openmp(bool enabled) {
  using get_fn = int (*)();
  using set_fn = void (*)(int);
  auto get = reinterpret_cast<get_fn>(dlsym(RTLD_DEFAULT, "omp_get_max_active_levels"));
  auto set = reinterpret_cast<set_fn>(dlsym(RTLD_DEFAULT, "omp_set_max_active_levels"));
  if (!get || !set) return;
  static const int initial = get();
  set(enabled ? std::max(initial, 1) : 0);
}

}  // namespace tendril::solvers
