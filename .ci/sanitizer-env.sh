# Sanitizer settings for the clang ASan + UBSan tree (build-asan) and the fuzz targets. Source
# it before building that tree (gtest discovery runs the tests), testing it or fuzzing:
#   source .ci/sanitizer-env.sh
# The suppression files hold reports from system libraries only, never from Tendril's code.
_tendril_ci=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
export ASAN_OPTIONS=detect_leaks=1:detect_stack_use_after_return=1:check_initialization_order=1:strict_init_order=1:strict_string_checks=1
export LSAN_OPTIONS=suppressions=$_tendril_ci/lsan.supp:print_suppressions=0
export UBSAN_OPTIONS=suppressions=$_tendril_ci/ubsan.supp:print_stacktrace=1:halt_on_error=1
unset _tendril_ci
