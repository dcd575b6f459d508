#!/usr/bin/env bash
# tendril control on the bundled Finger scenario: it exits 0 with control.csv, summary.json, the
# plotting script and the plot it drew (--no-plot: none); scripts/plot_control.py redraws it, and
# refuses a folder without control.csv.
set -euo pipefail
cli=$1; python=$2; source_dir=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export MPLBACKEND=Agg
PATH=$(dirname "$python"):$PATH "$cli" control "$source_dir/scenes/finger/control.yaml" --out "$tmp/run" -q
for f in control.csv summary.json plot_control.py control.png; do [ -s "$tmp/run/$f" ] || { echo "no $f"; exit 1; }; done
"$cli" control "$source_dir/scenes/finger/control.yaml" --out "$tmp/noplot" -q --no-plot
[ ! -e "$tmp/noplot/control.png" ] || { echo "--no-plot drew control.png"; exit 1; }
"$python" "$source_dir/scripts/plot_control.py" "$tmp/run" --png "$tmp/control.png"
[ -s "$tmp/control.png" ] || { echo "no plot"; exit 1; }
if "$python" "$source_dir/scripts/plot_control.py" "$tmp/nothing" 2> "$tmp/err.txt"; then
  echo "plot_control.py accepted a folder without control.csv"; exit 1
fi
grep -q "control.csv" "$tmp/err.txt" || { echo "unclear message: $(cat "$tmp/err.txt")"; exit 1; }
echo "control run and plot: ok"
