// A warmed-up step allocates nothing in Tendril's own code. operator new (all C++
// allocation: std::vector, std::function, ...) and malloc/calloc/realloc (which CHOLMOD,
// OpenBLAS and TBB use) are counted around a step; the test asserts no operator new and
// reports the malloc calls made by the libraries.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "engine/mesh_gen/box_mesh.hpp"
#include "engine/model.hpp"
#include "engine/state.hpp"
#include "engine/step/stages.hpp"

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void __libc_free(void*);
}

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_new{0}, g_malloc{0};
}  // namespace

extern "C" void* malloc(size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_malloc;
  return __libc_malloc(n);
}
extern "C" void* calloc(size_t a, size_t b) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_malloc;
  return __libc_calloc(a, b);
}
extern "C" void* realloc(void* p, size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_malloc;
  return __libc_realloc(p, n);
}
extern "C" void free(void* p) { __libc_free(p); }

void* operator new(size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_new;
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, size_t) noexcept { __libc_free(p); }

using namespace tendril;

namespace {

struct Counts {
  long news, mallocs;
};

// One step of the static pipeline: rotations, forces and tangent, factorization, free motion.
template <class Step>
Counts count_step(const Step& step) {
  g_new = 0;
  g_malloc = 0;
  g_counting = true;
  step();
  g_counting = false;
  return {g_new.load(), g_malloc.load()};
}

SceneDef scene(LinearSolverKind kind, PcgPreconditionerKind pre) {
  SceneDef s;
  s.path = "alloc";
  s.material.young = 1000;
  s.material.poisson = 0.3;
  s.material.mass_density = 1;
  s.gravity = {0, 0, -1};
  s.solver.linear = kind;
  s.solver.preconditioner = pre;
  FixedDef clamp;
  clamp.select.kind = Selector::Kind::Box;
  clamp.select.box = {-1, -1, -1, 1e-9, 2, 2};
  s.fixed.push_back(clamp);
  return s;
}

void expect_no_allocation(const char* name, LinearSolverKind kind, PcgPreconditionerKind pre, int cells) {
  auto m = build_model(scene(kind, pre), box_mesh({4, 1, 1}, {4 * cells, cells, cells}));
  State st = m->make_state();
  auto step = [&] {
    step::rotations(*m, st);
    step::internal_forces(*m, st, true);
    if (kind == LinearSolverKind::Cholmod) step::factorize(*m, st);
    step::free_motion(*m, st);
    for (int32_t i = 0; i < m->n_free; ++i) st.u[m->free_dofs[i]] += 0.1 * st.dx[i];
  };
  step();  // warm up: first factorization and solve size their workspaces
  step();
  const Counts c = count_step(step);
  std::printf("%s (%d tets): operator new %ld, malloc/calloc/realloc %ld (libraries: Eigen GEMM blocks over 128 KiB, CHOLMOD, TBB)\n", name,
              m->n_tets, c.news, c.mallocs);
  ::testing::Test::RecordProperty(std::string(name) + "_library_mallocs", std::to_string(c.mallocs));
  EXPECT_EQ(c.news, 0) << name;
}

}  // namespace

TEST(NoAllocation, WarmStepWithCholmod) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
  expect_no_allocation("cholmod-small", LinearSolverKind::Cholmod, PcgPreconditionerKind::Jacobi, 2);  // serial loops
  expect_no_allocation("cholmod-parallel", LinearSolverKind::Cholmod, PcgPreconditionerKind::Jacobi, 10);  // TBB loops
}

TEST(NoAllocation, WarmStepWithPcg) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
  expect_no_allocation("pcg-jacobi", LinearSolverKind::Pcg, PcgPreconditionerKind::Jacobi, 10);
  expect_no_allocation("pcg-stale-cholesky", LinearSolverKind::Pcg, PcgPreconditionerKind::StaleCholesky, 10);
}

// The counter itself works: a vector allocation inside the window is seen.
TEST(NoAllocation, CounterSeesAllocations) {
  const Counts c = count_step([] {
    std::vector<double> v(1000);
    v[3] = 1;
    volatile double sink = v[3];
    (void)sink;
  });
  EXPECT_GE(c.news, 1);
}
