#!/usr/bin/env bash
# Runs every examples/python script with small arguments (the module on PYTHONPATH, matplotlib
# headless), each writing its plot into a temporary folder; any failing script fails the test.
set -euo pipefail
python=$1; source_dir=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export MPLBACKEND=Agg
ex=$source_dir/examples/python
"$python" "$ex/finger_inverse_path.py" --periods 20 --plot "$tmp/path.png"
"$python" "$ex/diamond_workspace.py" --count 4 --threads 2 --plot "$tmp/workspace.png"
"$python" "$ex/finger_design_sweep.py" --heights 3 --moduli 300 1200 --plot "$tmp/design.png"
TENDRIL_NOTEBOOK_PNG=$tmp/notebook.png "$python" "$ex/notebook.py"
for f in path workspace design notebook; do
  [ -s "$tmp/$f.png" ] || { echo "no plot $f.png"; exit 1; }
done
echo "examples/python: all ran"
