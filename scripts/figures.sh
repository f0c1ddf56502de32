#!/usr/bin/env bash
# Regenerates docs/figures/ (and docs/figures/README.md, the table of measured numbers) from
# meshes the project generates: data/meshes/*.obj, data/recipes/*.json and a noise-displaced
# "rock" sphere made here. With ../shared/meshes present, the same payload study on the bunny and
# the armadillo goes to build/figures-shared/ (never committed: licensed data).
#
#   scripts/figures.sh [MESHBITS_BINARY]     (default build/release/meshbits)
#
# Figures (docs/render.md explains each):
#   payload_<mesh>_<k>bits_{far,close}.png  a pseudo-random payload filling the lowest k bits per
#                                           coordinate (k = 0, 4, 8, 12, 16, 20; "default": the
#                                           default tolerance's capacity): paper Fig. 2/3
#   ao_<mesh>_<b>bits.png, ao_<mesh>_float.png  decoded b-bit AO next to the float bake: Fig. 4
#   fracture_<recipe>.png                   a recipe's fragments, exploded
# Deterministic: the same binary gives the same PNG bytes (payloads come from a seeded generator).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-$root/build/release/meshbits}
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
[[ -x $bin ]] || { echo "figures.sh: $bin not built (cmake --build build/release --target meshbits)" >&2; exit 2; }
out=$root/docs/figures
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$out"
size=512

# A rock: geodesic sphere (icosahedron split 5 times), radius displaced by a sum of sines.
rock_obj() {
  python3 - "$1" <<'EOF'
import math, sys
t = (1 + 5 ** 0.5) / 2
v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
     (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
v = [tuple(c / math.sqrt(sum(x * x for x in p)) for c in p) for p in v]
f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
     (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5),
     (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
for _ in range(5):
    mid = {}
    def m(a, b):
        k = (min(a, b), max(a, b))
        if k not in mid:
            p = [(v[a][i] + v[b][i]) / 2 for i in range(3)]
            n = math.sqrt(sum(x * x for x in p))
            v.append(tuple(x / n for x in p))
            mid[k] = len(v) - 1
        return mid[k]
    nf = []
    for a, b, c in f:
        ab, bc, ca = m(a, b), m(b, c), m(c, a)
        nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
    f = nf
def r(p):
    x, y, z = p
    s = 0.0
    for i, (fx, fy, fz, a) in enumerate([(3.1, 2.3, 1.7, .12), (5.3, 4.1, 6.7, .06), (11.3, 9.7, 8.9, .03),
                                          (19.1, 23.3, 17.9, .015)]):
        s += a * math.sin(fx * x + i) * math.sin(fy * y + 2 * i) * math.sin(fz * z + 3 * i)
    return 0.8 * (1 + s)
with open(sys.argv[1], "w") as o:
    o.write("# rock: geodesic sphere (5 subdivisions), radius 0.8 x (1 + sum of sines), scripts/figures.sh\n")
    for p in v:
        k = r(p)
        o.write("v %.9g %.9g %.9g\n" % (p[0] * k, p[1] * k, p[2] * k))
    for a, b, c in f:
        o.write("f %d %d %d\n" % (a + 1, b + 1, c + 1))
EOF
}

# Pseudo-random bytes (seeded: the same every run).
random_file() {  # random_file PATH BYTES SEED
  python3 -c "import random,sys; r=random.Random(int(sys.argv[3])); open(sys.argv[1],'wb').write(bytes(r.getrandbits(8) for _ in range(int(sys.argv[2]))))" "$1" "$2" "$3"
}

# `--bits K`, or nothing for K = default (the default tolerance).
bits_flag() { [[ $1 == default ]] || echo "--bits $1"; }

# The payload size that fills `k` bits per coordinate of MESH: the largest blob `embed` accepts.
fill_bytes() {  # fill_bytes MESH K
  local lo=0 hi n
  local k=$2; [[ $k == default ]] && k=23
  hi=$("$bin" info --json "$1" | python3 -c "import json,sys; d=json.load(sys.stdin); print(3*d['vertices']*$k//8+64)" 2>/dev/null || echo 1000000)
  while (( lo + 1 < hi )); do
    n=$(( (lo + hi) / 2 ))
    head -c "$n" /dev/zero > "$tmp/probe.bin"
    if "$bin" embed "$1" -o "$tmp/probe.${1##*.}" --file "$tmp/probe.bin" --name fill $(bits_flag "$2") -q 2>/dev/null; then lo=$n; else hi=$n; fi
  done
  echo "$lo"
}

json_field() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2], {}, {'d': d}))" "$@"; }

table=$tmp/table.md
{
  echo "# Figures"
  echo
  echo "Made by \`scripts/figures.sh\` with \`meshbits render\` / \`meshbits compare\` at ${size}x${size}; every number below"
  echo "is the compare output against the unmodified mesh under the same camera (max and mean |difference| in 1/255,"
  echo "PSNR, pixels differing by more than 1/255, max vertex displacement relative to the bounding-box diagonal and"
  echo "to the shortest edge at that vertex, largest face-normal change). docs/render.md explains the figures."
  echo
} > "$table"

# ---- Figure 2/3: payload in the lowest k bits ---------------------------------------------------
payload_study() {  # payload_study MESH LABEL DEST CLOSE_ZOOM
  local mesh=$1 label=$2 dest=$3 zoom=$4
  mkdir -p "$dest"
  {
    echo "## Payload in the lowest k bits per coordinate: $label (paper Fig. 2/3)"
    echo
    echo "| k | far | close (zoom $zoom) | far: max / mean / PSNR / >1/255 | close: max / mean / PSNR / >1/255 | displacement / diagonal | / shortest edge | normal change |"
    echo "|---|---|---|---|---|---|---|---|"
  } >> "$table"
  for k in 0 default 4 8 12 16 20; do
    local enc=$tmp/${label}_$k.${mesh##*.}
    if [[ $k == 0 ]]; then
      cp "$mesh" "$enc"
    else
      local n; n=$(fill_bytes "$mesh" "$k")
      random_file "$tmp/payload.bin" "$n" "${k/default/99}"
      "$bin" embed "$mesh" -o "$enc" --file "$tmp/payload.bin" --name fill $(bits_flag "$k") -q
    fi
    "$bin" render "$enc" -o "$dest/payload_${label}_${k}bits_far.png" --size "$size" -q
    "$bin" render "$enc" -o "$dest/payload_${label}_${k}bits_close.png" --size "$size" --zoom "$zoom" -q
    "$bin" compare "$mesh" "$enc" --size "$size" --json > "$tmp/far.json"
    "$bin" compare "$mesh" "$enc" --size "$size" --zoom "$zoom" --json > "$tmp/close.json"
    local f c g
    f=$(json_field "$tmp/far.json" "'%d / %.3g / %s / %.3g%%' % (d['max_pixel_diff'], d['mean_pixel_diff'], 'inf' if d['psnr_db'] is None else '%.1f dB' % d['psnr_db'], 100*d['fraction_over_1'])")
    c=$(json_field "$tmp/close.json" "'%d / %.3g / %s / %.3g%%' % (d['max_pixel_diff'], d['mean_pixel_diff'], 'inf' if d['psnr_db'] is None else '%.1f dB' % d['psnr_db'], 100*d['fraction_over_1'])")
    g=$(json_field "$tmp/far.json" "'%.2g | %.2g | %.2g deg' % (d['geometry']['max_relative_to_diagonal'], d['geometry']['max_relative_to_edge'], d['geometry']['max_normal_change_deg'])")
    echo "| $k | ![](payload_${label}_${k}bits_far.png) | ![](payload_${label}_${k}bits_close.png) | $f | $c | $g |" >> "$table"
  done
  echo >> "$table"
}

rock_obj "$tmp/rock.obj"
payload_study "$tmp/rock.obj" rock "$out" 6

# ---- Figure 4: AO at 3..6 bits vs float AO -----------------------------------------------------
ao_mesh=$root/data/meshes/bulb.obj
"$bin" render "$ao_mesh" -o "$out/ao_bulb_float.png" --size "$size" --ao=bake -q
{
  echo "## AO at 3, 4, 5, 6 bits against float AO: bulb (paper Fig. 4)"
  echo
  echo "| AO | image | pixels vs float AO: max / mean / PSNR / >1/255 |"
  echo "|---|---|---|"
  echo "| float (baked, 256 rays) | ![](ao_bulb_float.png) | reference |"
} >> "$table"
for b in 3 4 5 6; do
  "$bin" encode-ao "$ao_mesh" -o "$tmp/ao_$b.obj" --bits "$b" -q
  "$bin" render "$tmp/ao_$b.obj" -o "$out/ao_bulb_${b}bits.png" --size "$size" --ao -q
  "$bin" compare "$out/ao_bulb_float.png" "$out/ao_bulb_${b}bits.png" --json > "$tmp/ao.json"
  r=$(json_field "$tmp/ao.json" "'%d / %.3g / %s / %.3g%%' % (d['max_pixel_diff'], d['mean_pixel_diff'], 'inf' if d['psnr_db'] is None else '%.1f dB' % d['psnr_db'], 100*d['fraction_over_1'])")
  echo "| $b bits (decoded) | ![](ao_bulb_${b}bits.png) | $r |" >> "$table"
done
echo >> "$table"

# ---- fracture examples, exploded ---------------------------------------------------------------
{
  echo "## Fracture recipes (data/recipes), fragments exploded"
  echo
  echo "| recipe | fragments |"
  echo "|---|---|"
} >> "$table"
for recipe in bulb_8_fragments sphere_plane_noise cube_crack_cellular vase_three_pieces; do
  json=$root/data/recipes/$recipe.json
  mesh=$root/data/recipes/$(json_field "$json" "d['mesh']")
  "$bin" encode-fracture "$mesh" "$json" -o "$tmp/$recipe.obj" -q
  "$bin" render "$tmp/$recipe.obj" -o "$out/fracture_$recipe.png" --size "$size" --fragments --explode 0.25 -q
  echo "| \`$recipe\` | ![](fracture_$recipe.png) |" >> "$table"
done
echo >> "$table"
cp "$table" "$out/README.md"

# ---- the shared meshes (licensed: local only) --------------------------------------------------
shared=$root/../shared/meshes
if [[ -d $shared ]]; then
  local_out=$root/build/figures-shared
  mkdir -p "$local_out"
  : > "$table"
  for m in stanford-bunny armadillo; do
    [[ -f $shared/$m.obj ]] && payload_study "$shared/$m.obj" "$m" "$local_out" 6
  done
  cp "$table" "$local_out/README.md"
  echo "figures.sh: shared-mesh figures in $local_out"
else
  echo "figures.sh: $shared not found: shared-mesh figures skipped"
fi
du -sh "$out"
