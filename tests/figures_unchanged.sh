#!/bin/bash
# Proof that a refactoring changed no output: runs every command that draws (and the
# commands whose code moved) with two kirchhoff binaries, BEFORE and AFTER, and compares
# every file. Figures (SVG, PNG) must be byte-identical; Parquet tables must have equal
# data and equal metadata; reports, manifests and stdout must be equal once provenance is
# masked: timestamps and run ids, the git commit, SHA-256 and spec hashes (of files and
# specs that embed those), durations.
#
#   bash tests/figures_unchanged.sh BEFORE_BIN AFTER_BIN [WORKDIR]
#
# Needs a Python with pyarrow (PYTHON=..., default python3; `make` uses .venv). Exit 0
# when nothing but provenance differs, 1 otherwise (the differences are listed).
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: $0 BEFORE_BIN AFTER_BIN [WORKDIR]" >&2; exit 2; }
BEFORE=$(realpath "$1"); AFTER=$(realpath "$2")
WORK=${3:-$(mktemp -d)}
REPO=$(cd "$(dirname "$0")/.." && pwd)
PY=${PYTHON:-python3}
mkdir -p "$WORK"

capture() { # BIN OUT: the binary is copied to one path, so command lines are equal
    local bin=$1 out=$2
    mkdir -p "$WORK/bin"; cp "$bin" "$WORK/bin/kirchhoff"
    local B="$WORK/bin/kirchhoff"
    rm -rf "$out"; mkdir -p "$out"
    (
    cd "$out"
    cat > ens.toml <<'T'
name = "ens-small"
t_end = 20.0
rtol = 1e-10
samples = 401
lyapunov = true
lyapunov_t_end = 30.0
lyapunov_interval = 1.0
[targets]
p_dot_p = 446.3902
energy = 85.6795
l_dot_p = 0.0
[[member]]
label = "dark grey"
p = "0,-?,0"
l = "+?,0,0.02"
[[member]]
label = "family P along -a"
p = "-?,0,0"
l = "0,+?,0"
vary = "l_c"
grid = { linspace = [0.1, 1.1, 3] }
T
    run() { local n=$1; shift; local rc=0; "$B" "$@" > "$n.stdout" 2> "$n.stderr" || rc=$?; echo "$n: rc=$rc" >> rc.txt; }
    run zones zones --out zones --threads 2
    run atlas atlas "$REPO/tests/browser/atlas.toml" --out atlas --threads 2
    run atlas_sh atlas "$REPO/tests/browser/atlas.toml" --out atlas-sh --threads 2 --shards 2 --shard 0-1
    run atlas_merge merge atlas-sh --out atlas-merged
    run orbits orbits --out orbits
    run traj_png trajectory --figure tcflipreg --t-end 400 --body-frame --out tc.parquet --plot tc.png
    run traj_svg trajectory --figure tcflipreg --t-end 400 --body-frame --out tc2.parquet --plot tc.svg
    run poinc_png poincare --figure tcflipchao --t-end 2000 --plane p_c=0 --direction rising --axes l_a,l_b --out sec.parquet --plot sec.png
    run poinc_svg poincare --figure tcflipchao --t-end 2000 --plane p_c=0 --direction rising --axes l_a,l_b --out sec2.parquet --plot sec.svg
    run ens_png ensemble ens.toml --out ens --threads 2
    run ens_svg ensemble ens.toml --out ens-svg --threads 2 --plot-format svg
    run ens_sh ensemble ens.toml --out ens-sh --threads 2 --shards 2 --shard 0-1
    run ens_merge merge ens-sh --out ens-merged
    run pure_png pure --axis all --range 0,2,401 --out pure.parquet --plot pure.png
    run pure_svg pure --axis a --range 0,2,101 --out pure2.parquet --plot pure.svg
    run orbit_find orbit find --preset zone2fol:adarkgrey --section p_b=0
    run orbit_cont orbit continue --from-mode T_c --at-boundary 2.2705 --out fam.parquet --events fam-ev.parquet
    run integrate integrate --p 2,0,0.0001 --l 0.0001,0.0001,1 --t-end 200 --out run.parquet
    run lyap lyapunov --figure flutterchaotic --t-end 200 --json
    run floquet floquet --mode T_a --ratio 2.3
    # bad input: the same one line and exit code 2
    run bad_plot trajectory --figure tcflipreg --t-end 10 --out bad.parquet --plot bad.jpg
    run bad_plot2 pure --axis all --range 0,2,11 --out bad2.parquet --plot bad.pdf
    run bad_fig poincare --figure nosuch --t-end 10 --plane p_c=0 --out bad3.parquet
    run bad_plane poincare --figure tcflipchao --t-end 10 --plane q_c=0 --out bad4.parquet
    run bad_sect orbit find --preset zone2fol:adarkgrey --section p_b
    run bad_segs orbits --out orbits-bad --segments 0
    run bad_seg2 orbit continue --from-mode T_c --segments 500
    run bad_rtol integrate --p 2,0,0 --l 0,0,1 --t-end 1 --rtol 1 --out bad5.parquet
    run bad_zero lyapunov --p 0,0,0 --l 0,0,0 --t-end 1
    run bad_atlas zones "$REPO/tests/browser/atlas.toml" --out bad6
    run bad_merge merge ens --out bad7
    )
}

capture "$BEFORE" "$WORK/before"
capture "$AFTER" "$WORK/after"
"$PY" - "$WORK/before" "$WORK/after" <<'PYEOF'
import os, re, sys
import pyarrow.parquet as pq
A, B = sys.argv[1], sys.argv[2]
MASKS = [
    (re.compile(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ(-\d+-\d+)?"), "TIME"),   # created, run ids
    (re.compile(r"\b[0-9a-f]{40}(-dirty)?\b"), "COMMIT"),                 # git commit
    (re.compile(r"\b[0-9a-f]{64}\b"), "HASH"),                            # SHA-256, spec hash
    (re.compile(r'("seconds"\s*:\s*)[0-9.e+-]+'), r"\1S"),                # durations
    (re.compile(r"\d+\.\d+ (s|ms)\b"), r"N \1"),                          # durations on stdout
    (re.compile(r'("bytes"\s*:\s*)\d+'), r"\1N"),                         # sizes of files with provenance
]
def mask(t):
    for r, s in MASKS:
        t = r.sub(s, t)
    return t
def kv(md):
    return {k.decode(): mask(v.decode(errors="replace")) for k, v in (md or {}).items() if k != b"ARROW:schema"}
files = sorted(os.path.relpath(os.path.join(d, f), A) for d, _, fs in os.walk(A) for f in fs)
filesb = sorted(os.path.relpath(os.path.join(d, f), B) for d, _, fs in os.walk(B) for f in fs)
bad, counts = [], {}
if files != filesb:
    bad.append(f"file lists differ: {sorted(set(files) ^ set(filesb))}")
for f in files:
    a, b = os.path.join(A, f), os.path.join(B, f)
    if not os.path.exists(b):
        continue
    ext = os.path.splitext(f)[1]
    ba, bb = open(a, "rb").read(), open(b, "rb").read()
    if ext in (".svg", ".png"):
        kind = "figures byte-identical"
        if ba != bb:
            bad.append(f"figure differs: {f}")
    elif ext == ".parquet":
        kind = "tables with equal data and metadata"
        ta, tb = pq.read_table(a), pq.read_table(b)
        if not ta.replace_schema_metadata(None).equals(tb.replace_schema_metadata(None)):
            bad.append(f"table data differ: {f}")
        if kv(pq.ParquetFile(a).metadata.metadata) != kv(pq.ParquetFile(b).metadata.metadata):
            bad.append(f"table metadata differ beyond provenance: {f}")
        if kv(ta.schema.metadata) != kv(tb.schema.metadata):
            bad.append(f"schema metadata differ beyond provenance: {f}")
    else:
        kind = "other files equal (" + ("bytes" if ba == bb else "provenance masked") + ")"
        if mask(ba.decode(errors="replace")) != mask(bb.decode(errors="replace")):
            bad.append(f"differs beyond provenance: {f}")
    counts[kind] = counts.get(kind, 0) + 1
for k, v in sorted(counts.items()):
    print(f"{v:4} {k}")
for b in bad:
    print("DIFFERENT:", b)
sys.exit(1 if bad else 0)
PYEOF
