#!/usr/bin/env bash
# Installs the built tree into a temporary prefix, then builds examples/embed against it with
# find_package(Tendril) and runs its inverse control loop on the Finger. The installed headers
# must be the public ones only (include/tendril/*.hpp): the engine's stay private.
set -euo pipefail
build_dir=$1; source_dir=$2; python=${3:-}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build_dir" --prefix "$tmp/prefix" > "$tmp/install.log"
private=$(find "$tmp/prefix/include" -type f ! -regex "$tmp/prefix/include/tendril/[^/]*\.hpp" | head -5)
if [ -n "$private" ]; then
  echo "private headers were installed: $private"; exit 1
fi
[ -f "$tmp/prefix/include/tendril/tendril.hpp" ] || { echo "the public headers were not installed"; exit 1; }
# the example uses the compiler Tendril was built with (a sanitized build is clang's)
cxx=$(sed -n 's/^CMAKE_CXX_COMPILER:[A-Z]*=//p' "$build_dir/CMakeCache.txt")
cmake -S "$source_dir/examples/embed" -B "$tmp/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      ${cxx:+-DCMAKE_CXX_COMPILER="$cxx"} \
      -DCMAKE_PREFIX_PATH="$tmp/prefix" > "$tmp/configure.log" || { cat "$tmp/configure.log"; exit 1; }
cmake --build "$tmp/build" > "$tmp/build.log" || { cat "$tmp/build.log"; exit 1; }
"$tmp/build/finger_control" "$source_dir/scenes/finger/finger.vtk"
# the Python module, where cmake --install put it, imports and solves (when it was built)
if [ -n "$python" ]; then
  # (a temporary prefix is on no interpreter's path: PYTHONPATH points at it; that the directory is
  # where the interpreter looks under a real prefix is python/CMakeLists.txt's sysconfig rule)
  pydir=$(sed -n 's/^TENDRIL_PYTHON_INSTALLED_DIR:[A-Z]*=//p' "$build_dir/CMakeCache.txt")
  [ -f "$tmp/prefix/$pydir/tendril.pyi" ] || { echo "no type stubs in $tmp/prefix/$pydir"; exit 1; }
  PYTHONPATH="$tmp/prefix/$pydir" "$python" -c "
import tendril
m = tendril.Model(tendril.Scene.load('$source_dir/scenes/finger/finger.yaml'))
r = tendril.solve(m.make_state())
assert r.converged, r.status
print('installed module:', tendril.__file__, '-', r.status)"
fi
