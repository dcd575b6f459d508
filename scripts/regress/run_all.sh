#!/bin/bash
# Runs every bundled scene (tendril run), three sweeps and the hard load cases in scenes/ with the
# tendril binary BIN, writing each job's outputs under OUT. For refactors that must not change
# behaviour: run it with the binary before and after, then compare.py OUT_BEFORE OUT_AFTER.
# usage: scripts/regress/run_all.sh BIN OUT        (from the repository root; about 15 s)
set -u
bin=$(realpath "$1"); out=$2
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
rm -rf "$out"; mkdir -p "$out"; out=$(realpath "$out")
cd "$root"
for s in scenes/*/*.yaml "$here"/scenes/*.yaml; do
  n=$(echo "$s" | sed "s#^$here/scenes/#hard_#; s#^scenes/##; s#/#_#; s#.yaml\$##")
  case $n in *workspace*|*reachability*|*design*) continue;; esac
  timeout 300 "$bin" run "$s" --out "$out/$n" -j2 > "$out/$n.stdout" 2> "$out/$n.stderr"
  echo "$n rc=$?"
done
for s in finger/workspace finger/reachability finger/workspace-fine; do
  b=$(basename $s)
  "$bin" sweep scenes/$s.yaml --out "$out/sw_$b" -j2 > /dev/null 2> "$out/sw_$b.stderr"
  echo "sw_$b rc=$?"
done
