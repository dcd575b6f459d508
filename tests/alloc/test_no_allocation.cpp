// A warmed-up step allocates nothing in Tendril's own code, stage by stage. Every allocation entry
// point is hooked and counted around each stage: operator new in all its forms (plain, array,
// nothrow, aligned), malloc, calloc, realloc, aligned_alloc, posix_memalign, memalign, valloc and
// pvalloc. The test runs every stage of the constrained step (rotations, forces and tangent, the
// known constraint forces, factorization, free motion, constraints, compliance, QP, correction)
// on a scene with a cable and an effector, with the native factor and with CHOLMOD's numeric
// factorization really running (supernodal and simplicial), on the PCG path and on the real-time
// path (a stale factor refined by PCG). It asserts zero allocations of either kind in every stage
// but CHOLMOD's factorization, whose library allocations (its workspace per call) are counted and
// printed: that is the list of what the libraries allocate. Each allocation is attributed by its
// caller's address (dladdr): this executable (Tendril, with Eigen and the STL inlined) or a shared
// library. The 24,000-tet native case has supernodes wide enough that Eigen's level-3 kernels
// would pack into heap blocks (136 per factorization before solvers/dense_kernels.hpp gave them
// their packing space): it is asserted like every other stage.
#include <dlfcn.h>
#include <gtest/gtest.h>
#include <malloc.h>
#include <tbb/global_control.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <new>
#include <string>
#include <vector>

#include "engine/mesh_gen/box_mesh.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/step/constraint_stages.hpp"
#include "engine/step/stages.hpp"
#include "engine/engine_fixtures.hpp"
#include "support/test_support.hpp"

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);
}

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_new{0}, g_malloc{0};
// the callers of the allocations counted (return addresses), resolved to their shared objects
// after the window closes (dladdr), so that each one is attributed to Tendril or to a library
constexpr int kCallers = 1 << 16;
void* g_callers[kCallers];
std::atomic<int> g_n_callers{0};
void record(void* caller) {
  const int i = g_n_callers.fetch_add(1, std::memory_order_relaxed);
  if (i < kCallers) g_callers[i] = caller;
}
#define count_malloc()                                         \
  do {                                                         \
    if (g_counting.load(std::memory_order_relaxed)) {          \
      ++g_malloc;                                              \
      record(__builtin_return_address(0));                     \
    }                                                          \
  } while (0)
#define count_new()                                            \
  do {                                                         \
    if (g_counting.load(std::memory_order_relaxed)) {          \
      ++g_new;                                                 \
      record(__builtin_return_address(0));                     \
    }                                                          \
  } while (0)
void* aligned(size_t alignment, size_t n) {
  return __libc_memalign(alignment < sizeof(void*) ? sizeof(void*) : alignment, n ? n : 1);
}
}  // namespace

extern "C" void* malloc(size_t n) {
  count_malloc();
  return __libc_malloc(n);
}
extern "C" void* calloc(size_t a, size_t b) {
  count_malloc();
  return __libc_calloc(a, b);
}
extern "C" void* realloc(void* p, size_t n) {
  count_malloc();
  return __libc_realloc(p, n);
}
extern "C" void* aligned_alloc(size_t alignment, size_t n) {
  count_malloc();
  return aligned(alignment, n);
}
extern "C" void* memalign(size_t alignment, size_t n) {
  count_malloc();
  return aligned(alignment, n);
}
extern "C" int posix_memalign(void** out, size_t alignment, size_t n) {
  count_malloc();
  void* p = aligned(alignment, n);
  if (!p) return 12;  // ENOMEM
  *out = p;
  return 0;
}
extern "C" void* valloc(size_t n) {
  count_malloc();
  return aligned(4096, n);
}
extern "C" void* pvalloc(size_t n) {
  count_malloc();
  return aligned(4096, (n + 4095) / 4096 * 4096);
}
extern "C" void free(void* p) { __libc_free(p); }

void* operator new(size_t n) {
  count_new();
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](size_t n) {
  count_new();
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new(size_t n, const std::nothrow_t&) noexcept {
  count_new();
  return __libc_malloc(n ? n : 1);
}
void* operator new[](size_t n, const std::nothrow_t&) noexcept {
  count_new();
  return __libc_malloc(n ? n : 1);
}
void* operator new(size_t n, std::align_val_t a) {
  count_new();
  if (void* p = aligned(size_t(a), n)) return p;
  throw std::bad_alloc();
}
void* operator new[](size_t n, std::align_val_t a) {
  count_new();
  if (void* p = aligned(size_t(a), n)) return p;
  throw std::bad_alloc();
}
void* operator new(size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  count_new();
  return aligned(size_t(a), n);
}
void* operator new[](size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  count_new();
  return aligned(size_t(a), n);
}
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, size_t) noexcept { __libc_free(p); }
void operator delete(void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete[](void* p, size_t, std::align_val_t) noexcept { __libc_free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { __libc_free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { __libc_free(p); }

using namespace tendril;

namespace {

struct Counts {
  long news = 0, mallocs = 0;
  long own = 0;                          ///< allocations called from this executable (Tendril, Eigen, the STL)
  std::map<std::string, long> libraries;  ///< those called from shared libraries, by library
};

Counts count(const std::function<void()>& f) {
  g_new = 0;
  g_malloc = 0;
  g_n_callers = 0;
  g_counting = true;
  f();
  g_counting = false;
  Counts c;
  c.news = g_new.load();
  c.mallocs = g_malloc.load();
  Dl_info self{};
  dladdr(reinterpret_cast<void*>(&count), &self);
  const int n = std::min(g_n_callers.load(), kCallers);
  for (int i = 0; i < n; ++i) {
    Dl_info info{};
    if (dladdr(g_callers[i], &info) && info.dli_fbase == self.dli_fbase) {
      ++c.own;
      if (std::getenv("TENDRIL_ALLOC_DEBUG"))
        std::fprintf(stderr, "own caller %p\n",
                     reinterpret_cast<void*>(static_cast<char*>(g_callers[i]) - static_cast<char*>(self.dli_fbase)));
    } else {
      std::string lib = info.dli_fname ? info.dli_fname : "?";
      lib = lib.substr(lib.find_last_of('/') + 1);
      ++c.libraries[lib];
    }
  }
  c.own += std::max(0, g_n_callers.load() - kCallers);  // beyond the record: counted against us
  return c;
}

// A 4 x 1 x 1 bar clamped at x = 0 under gravity, a cable along its top and a tip effector whose
// goal the inverse QP solves for (the cable's tension is the unknown).
SceneDef scene(LinearSolverKind kind, const std::string& factor, PcgPreconditionerKind pre, bool realtime) {
  SceneDef s = test::clamped_at_x0_scene("alloc (test)");
  s.material.mass_density = 1;
  s.gravity = {0, 0, -1};
  s.solver.linear = kind;
  s.solver.cholesky.kind = solvers::parse_factor_kind(factor);
  s.solver.preconditioner = pre;
  if (kind == LinearSolverKind::Pcg) return s;
  EffectorDef e;
  e.name = "tip";
  e.point = {3.9, 0.5, 0.5};
  e.goal = {3.9, 0.5, 0.9};
  s.effectors.push_back(e);
  ActuatorDef cable;
  cable.name = "cable";
  cable.pull_point = {-0.5, 0.8, 0.5};
  cable.has_pull_point = true;
  cable.points = {{1, 0.8, 0.5}, {2, 0.8, 0.5}, {3, 0.8, 0.5}, {3.8, 0.8, 0.5}};
  s.actuators.push_back(cable);
  s.task = TaskKind::Inverse;
  if (realtime) {  // the real-time path: steps mode on a stale factor refined by PCG
    s.mode = StaticMode::Steps;
    s.solver.refactor_drift = 1e9;
    s.solver.refactor_pcg_tolerance = 1e-8;
  }
  return s;
}

struct Stage {
  const char* name;
  std::function<void()> run;
};

void expect_no_allocation(const std::string& name, const SceneDef& s, int cells) {
  auto m = build_model(s, box_mesh({4, 1, 1}, {4 * cells, cells, cells}));
  State st = m->make_state();
  if (!s.effectors.empty()) st.goals[0] = s.effectors[0].goal;
  const TaskSpec task = s.task_spec();
  // PCG (no factor) runs the static task's stages; it has no constrained tasks
  const std::vector<Stage> static_stages = {
      {"rotations", [&] { step::rotations(*m, st); }},
      {"internal_forces", [&] { step::internal_forces(*m, st, true, step::Balance::Static); }},
      {"free_motion", [&] { step::free_motion(*m, st, step::Balance::Static); }},
  };
  const std::vector<Stage> constrained_stages = {
      {"rotations", [&] { step::rotations(*m, st); }},
      {"internal_forces", [&] { step::internal_forces(*m, st, true, step::Balance::Static); }},
      {"known_constraint_forces", [&] { step::add_known_constraint_forces(*m, st, task, true); }},
      {"factorize_tangent", [&] { step::factorize_tangent(*m, st, step::Balance::Static); }},
      {"free_motion", [&] { step::free_motion(*m, st, step::Balance::Static); }},
      {"constraints", [&] { step::constraints(*m, st); }},
      {"compliance", [&] { step::compliance(*m, st); }},
      {"qp", [&] { step::qp(*m, st, task, task.steps()); }},
      {"correction", [&] { step::correction(*m, st, task); }},
  };
  const std::vector<Stage>& stages = s.solver.linear == LinearSolverKind::Pcg ? static_stages : constrained_stages;
  // warm up: the first factorization and solves size their workspaces
  for (int k = 0; k < 3; ++k)
    for (const Stage& g : stages) g.run();
  std::string libraries;
  long library_total = 0;
  for (const Stage& g : stages) {
    const Counts c = count(g.run);
    EXPECT_EQ(c.news, 0) << name << ": stage " << g.name << " called operator new";
    EXPECT_EQ(c.own, 0) << name << ": stage " << g.name << " allocated in Tendril's own code (" << c.news
                        << " operator new, " << c.mallocs << " malloc-family calls in all)";
    for (const auto& [lib, k] : c.libraries) {
      libraries += std::string(libraries.empty() ? "" : "; ") + g.name + ": " + lib + " " + std::to_string(k);
      library_total += k;
    }
  }
  std::printf("%s (%d tets, factor %s): the libraries allocated %ld block(s)%s%s\n", name.c_str(), m->n_tets,
              solvers::factor_kind_name(s.solver.cholesky.kind), library_total, libraries.empty() ? "" : ": ",
              libraries.c_str());
  ::testing::Test::RecordProperty(name + "_library_allocations", libraries.empty() ? "none" : libraries);
}

}  // namespace

TEST(NoAllocation, EveryStageWithTheNativeFactor) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
  for (int cells : {2, 10})  // serial loops, then TBB loops
    expect_no_allocation("native-" + std::to_string(cells),
                         scene(LinearSolverKind::Cholmod, "native", PcgPreconditionerKind::Jacobi, false), cells);
}

// CHOLMOD's numeric factorization runs here (supernodal and simplicial forced; "auto" picks the
// native factor at these sizes): its own workspace allocations are counted apart and printed.
TEST(NoAllocation, EveryStageWithCholmodFactorizing) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
  for (const char* factor : {"supernodal", "simplicial"})
    expect_no_allocation(std::string("cholmod-") + factor,
                         scene(LinearSolverKind::Cholmod, factor, PcgPreconditionerKind::Jacobi, false), 10);
}

TEST(NoAllocation, EveryStageWithPcg) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
  expect_no_allocation("pcg-jacobi", scene(LinearSolverKind::Pcg, "auto", PcgPreconditionerKind::Jacobi, false), 10);
  expect_no_allocation("pcg-stale-cholesky",
                       scene(LinearSolverKind::Pcg, "auto", PcgPreconditionerKind::StaleCholesky, false), 10);
}

TEST(NoAllocation, EveryStageOnTheRealTimePath) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
  expect_no_allocation("realtime", scene(LinearSolverKind::Cholmod, "native", PcgPreconditionerKind::Jacobi, true), 10);
}

// The counters themselves work: each kind of allocation inside the window is seen.
TEST(NoAllocation, CounterSeesAllocations) {
  const Counts c = count([] {
    std::vector<double> v(1000);
    v[3] = 1;
    volatile double sink = v[3];
    (void)sink;
  });
  EXPECT_GE(c.news, 1);
  const Counts a = count([] {
    struct alignas(64) Block {
      double x[8];
    };
    auto* b = new Block;
    volatile double sink = b->x[0] = 1;
    (void)sink;
    delete b;
  });
  EXPECT_GE(a.news, 1);  // aligned operator new
  const Counts m = count([] {
    void* p = nullptr;
    if (posix_memalign(&p, 64, 256) == 0) free(p);
    void* q = aligned_alloc(64, 256);
    free(q);
    void* r = std::malloc(16);
    free(r);
  });
  EXPECT_GE(m.mallocs, 3);
}
