#!/usr/bin/env bash
# Prints the path of a Chromium for `make browser-check`: $CHROMIUM if set, else the first
# `chromium` / `chromium-browser` on PATH, installing Debian's `chromium` package first when
# none is found and we are root (`apt-get update` only if the package lists lack it).
# Exit codes: 0 found (path on stdout); 77 none and not root, so it cannot install one
# (after one line "browser check skipped: …" on stderr: `make browser-check`, and so
# `make test`, then skip the check and pass; CI runs as root and always runs it); 2 a
# $CHROMIUM that is not an executable; other codes are apt's.
set -euo pipefail
find() { command -v chromium || command -v chromium-browser || true; }
if [[ -n ${CHROMIUM:-} ]]; then
    if [[ ! -x $CHROMIUM ]]; then
        echo "browser-check: CHROMIUM=$CHROMIUM is not an executable file" >&2
        exit 2
    fi
    echo "$CHROMIUM"
    exit 0
fi
exe=$(find)
if [[ -z $exe ]]; then
    if [[ $(id -u) -ne 0 ]]; then
        echo "browser check skipped: no chromium on PATH and not root, so it cannot be" \
            "installed (to run it: apt-get install -y --no-install-recommends chromium as" \
            "root, or set CHROMIUM=/path/to/chromium)" >&2
        exit 77
    fi
    echo "browser-check: installing chromium from the Debian packages" >&2
    start=$(date +%s.%N)
    export DEBIAN_FRONTEND=noninteractive
    if ! apt-cache show chromium >/dev/null 2>&1; then
        apt-get update -qq >&2
    fi
    log=$(mktemp)
    if ! apt-get install -y -qq --no-install-recommends chromium >"$log" 2>&1; then
        tail -n 20 "$log" >&2
        rm -f "$log"
        exit 1
    fi
    rm -f "$log"
    awk -v a="$start" -v b="$(date +%s.%N)" \
        'BEGIN { printf "browser-check: chromium installed in %.1f s\n", b - a }' >&2
    exe=$(find)
fi
echo "$exe"
