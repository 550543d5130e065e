"""Issue 12's acceptance on a full atlas run (`make atlas-check`, after `make atlas`):
at every station of every family with `curves = true`, each stability boundary that the
zone finder reports (atlas-boundaries) is a station point of a traced curve of the same
mode and level (atlas-curves) within 1e-9 in r. Station points that are no zone-finder
boundary are counted and listed: windows the curves follow to a station where they are
too thin for the zone finder's sampling. Exit status 1 if a boundary is missing.

Usage: python tests/atlas_stations.py [DIR]   (default results/atlas)
"""
import sys
from collections import defaultdict

import pyarrow.parquet as pq

TOL = 1e-9


def main(d):
    bounds = pq.read_table(f"{d}/atlas-boundaries.parquet").to_pydict()
    curves = pq.read_table(f"{d}/atlas-curves.parquet").to_pydict()
    families = sorted(set(curves["family"]))
    missing_total = 0
    for fam in families:
        at = defaultdict(list)
        for i in range(len(bounds["body"])):
            if bounds["set"][i] == fam and bounds["kind"][i] == "stability":
                at[bounds["p"][i]].append((bounds["mode"][i], bounds["level"][i], bounds["r"][i]))
        pts = defaultdict(list)
        for i in range(len(curves["p"])):
            if curves["family"][i] == fam and curves["station"][i]:
                pts[curves["p"][i]].append((curves["mode"][i], curves["level"][i], curves["r"][i]))
        total = missing = extra = 0
        for p in sorted(at):
            for m, lv, r in at[p]:
                total += 1
                near = [abs(r - q[2]) for q in pts.get(p, []) if q[0] == m and q[1] == lv]
                best = min(near, default=float("inf"))
                if best > TOL:
                    missing += 1
                    print(f"{fam}: missing p = {p} {m} Tr C = {lv} r = {r!r} (nearest {best:.2e})")
            for m, lv, r in pts.get(p, []):
                if not any(b[0] == m and b[1] == lv and abs(b[2] - r) <= TOL for b in at[p]):
                    extra += 1
        print(
            f"{fam}: {total} zone-finder boundaries at {len(at)} stations, {missing} missing "
            f"from the curves; {extra} station points beyond the zone finder's boundaries"
        )
        missing_total += missing
    return 1 if missing_total else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "results/atlas"))
