#pragma once
// Failure tiers (STYLE.md 9): assert() for programmer errors, TENDRIL_CHECK for broken
// invariants (always on), and InputError for bad user input, whose message names the
// file, line or scene field at fault. The command-line tool turns InputError into a
// message on stderr and a non-zero exit.
#include <stdexcept>
#include <string>

namespace tendril {

/// Bad user input: a malformed file, an invalid scene field, a physically impossible parameter.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A numerical failure that is not the input's fault alone (singular tangent, Newton divergence).
class SolveError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

[[noreturn]] void check_failed(const char* expr, const char* file, int line, const std::string& msg);

}  // namespace tendril

#define TENDRIL_CHECK(cond, msg) \
  do { if (!(cond)) ::tendril::check_failed(#cond, __FILE__, __LINE__, (msg)); } while (0)
