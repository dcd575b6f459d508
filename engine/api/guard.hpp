#pragma once
// The public API's boundary (include/tendril/): every engine exception becomes api::Error, the
// one documented type, with its message unchanged and a kind that says whose fault it was.
#include <new>
#include <stdexcept>
#include <string>

#include "engine/error.hpp"
#include "tendril/error.hpp"

namespace tendril::api::detail {

/// Once per process, before the first call: warnings and notes go to stderr as "tendril warning:
/// ..." (unless the embedder configured spdlog's default logger already), and the BLAS (CHOLMOD's
/// supernodal kernels) runs on one thread as in `tendril run`, so answers are the command line's
/// to the last digit (unless TENDRIL_KEEP_BLAS_THREADS is set in the environment).
void init_once();

template <class F>
auto guarded(F&& f) -> decltype(f()) {
  try {
    init_once();
    return f();
  } catch (const Error&) {
    throw;
  } catch (const InputError& e) {
    throw Error(Error::Kind::Input, e.what());
  } catch (const SolveError& e) {
    throw Error(Error::Kind::Solve, e.what());
  } catch (const std::bad_alloc&) {
    throw Error(Error::Kind::Internal, "out of memory");
  } catch (const std::exception& e) {
    throw Error(Error::Kind::Internal, e.what());
  } catch (...) {
    throw Error(Error::Kind::Internal, "an exception that is not a std::exception");
  }
}

[[noreturn]] inline void usage(const std::string& message) { throw Error(Error::Kind::Usage, message); }
[[noreturn]] inline void bad_argument(const std::string& message) { throw Error(Error::Kind::Input, message); }

}  // namespace tendril::api::detail
