#!/usr/bin/env bash
# The viewer in a real browser. A 30-frame simulated tank run writes view.html and mesh.glb;
# headless Chromium with the network refused must draw the page, threshold it and pick from it
# (confmap/viz/web/test/view_test.mjs), and the glTF validator must pass mesh.glb. Then the same
# for the page `confmap view` writes from the run's files alone, and for `confmap mesh --map`.
#   view_browser_test.sh CONFMAP WEB_DIR WORK_DIR
set -euo pipefail
cli=$1 web=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
"$cli" simulate --scene tank --frames 30 --out "$work/sim"
"$cli" run --dataset "$work/sim" --out "$work/run" --save-map "$work/map.cmap"
for f in view.html mesh.glb trajectory.txt sparsification.png confidence_hist.png; do
  test -s "$work/run/$f" || { echo "run wrote no $f"; exit 1; }
done
node "$web/test/view_test.mjs" --page "$work/run/view.html" --ply "$work/run/surface_voxels.ply" \
  --screenshot "$work/run/screenshot.png"
node "$web/test/validate_gltf.mjs" "$work/run/mesh.glb"

# The page's title is its folder's name, and it goes into the page's inline data: a name holding
# "<!--<script>" must neither end that data early nor put the parser in the script's escaped state.
again="$work/again<!--<script>"
mkdir -p "$again"
cp "$work/run/"{mesh.ply,surface_voxels.ply,metrics.json,config.yaml,trajectory.txt} "$again/"
"$cli" view "$again"
if grep -qF -- '<!--<script>' "$again/view.html"; then echo "view.html carries the folder's name unescaped"; exit 1; fi
# These files are the thresholded map (a 30-frame run keeps patches of it), so less of it is drawn.
node "$web/test/view_test.mjs" --page "$again/view.html" --ply "$again/surface_voxels.ply" --min-drawn 0.03

"$cli" mesh --map "$work/map.cmap" --out "$work/mesh"
test -s "$work/mesh/view.html" || { echo "mesh --map wrote no view.html"; exit 1; }
node "$web/test/validate_gltf.mjs" "$work/mesh/mesh.glb"
echo "view_browser_test: passed"
