#!/usr/bin/env bash
# Builds each fuzz target's seed corpus, OUT/<target>/, from the bundled files: the small test
# files of tests/data/mesh_io and the meshes and scenes of scenes/ (files over 16 KiB are cut to
# their first 16 KiB), the two-tetrahedron mesh converted by gmsh to the binary encodings, and
# the VTK XML encodings written by make_vtu_seeds. Nothing is committed; CTest's FuzzCorpus
# test and fuzz/run.sh call it.
# usage: fuzz/make_corpus.sh OUT MAKE_VTU_SEEDS
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
out=$1
make_vtu_seeds=$2
max=16384

rm -rf "$out"
mkdir -p "$out"/{msh,vtk_legacy,vtk_xml,gid,stl,scene,server}

add() {  # TARGET FILE: a copy named after its folder and file, cut to $max bytes
  local to
  to=$out/$1/$(basename "$(dirname "$2")")-$(basename "$2")
  head -c "$max" "$2" > "$to"
  # a binary STL (84 + 50 n bytes) is cut to whole triangles and its count made to agree
  local n=$(( ($(stat -c %s "$2") - 84) / 50 ))
  if [ "$1" = stl ] && [ "$(stat -c %s "$2")" -eq $(( 84 + 50 * n )) ] && [ "$(stat -c %s "$2")" -gt "$max" ]; then
    n=$(( (max - 84) / 50 ))
    head -c $(( 84 + 50 * n )) "$2" > "$to"
    printf "$(printf '\\x%02x\\x%02x\\x%02x\\x%02x' $(( n & 255 )) $(( (n >> 8) & 255 )) $(( (n >> 16) & 255 )) $(( n >> 24 )))" |
      dd of="$to" bs=1 seek=80 conv=notrunc status=none
  fi
}

for f in "$src"/tests/data/mesh_io/* "$src"/scenes/*/*.{msh,vtk,vtu,gidmsh,stl}; do
  [ -f "$f" ] || continue
  case "$f" in
    *.msh) add msh "$f" ;;
    *.gidmsh) add gid "$f" ;;
    *.stl) add stl "$f" ;;
    *.vtk | *.vtu)  # legacy or XML: by content (diamond.vtk is XML)
      if head -c 64 "$f" | grep -q '^# vtk'; then add vtk_legacy "$f"; else add vtk_xml "$f"; fi ;;
  esac
done

# the binary encodings, which no small bundled file has
two_tets=$src/tests/data/mesh_io/two_tets_v41.msh
gmsh_save() {  # OUT_FILE FORMAT [-bin]
  gmsh "$two_tets" -save -format "${@:2}" -o "$1" > /dev/null
}
gmsh_save "$out/msh/two_tets-v22-binary.msh" msh22 -bin
gmsh_save "$out/msh/two_tets-v41-binary.msh" msh41 -bin
gmsh_save "$out/vtk_legacy/two_tets-binary.vtk" vtk -bin
gmsh_save "$out/vtk_legacy/two_tets-ascii.vtk" vtk
gmsh_save "$out/stl/two_tets-binary.stl" stl -bin
"$make_vtu_seeds" "$out/vtk_xml"

# scenes: the mesh and the cavity surfaces are the files fuzz_scene puts next to each input
for f in "$src"/scenes/*/*.yaml; do
  sed -E -e 's/^([[:space:]]*mesh:)[[:space:]]*[^][:space:]#,{}[]+/\1 mesh.msh/' \
         -e 's/((^|[[:space:]{,-])surface:)[[:space:]]*[^][:space:]#,{}[]+/\1 surface.stl/' \
      "$f" > "$out/scene/$(basename "$(dirname "$f")")-$(basename "$f")"
done

# the control server: request sequences, one request a line (fuzz_server)
printf '%s\n' '{"v": 1, "type": "hello"}' '{"v": 1, "type": "get_state"}' > "$out/server/hello"
printf '%s\n' '{"v": 1, "type": "set_target", "target": [-100.5836, -12.3664, 7.7101]}' \
  '{"v": 1, "type": "measure", "lengths": [76.5]}' '{"v": 1, "type": "measure", "lengths": [76.3]}' \
  '{"v": 1, "type": "get_state"}' > "$out/server/loop"
printf '%s\n' '{"v": 1, "type": "set_gains", "kp": 0.2, "ki": 0.001}' '{"v": 1, "type": "shutdown"}' > "$out/server/gains"
printf '%s\n' '{"v": 2}' 'nonsense' '[1,2]' '{"v": 1, "type": "measure", "lengths": [1e400]}' > "$out/server/bad"
