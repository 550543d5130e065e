#!/usr/bin/env bash
# Prints the path of a Chromium for `make browser-check`, installing Debian's `chromium`
# package first when none is found (as root; `apt-get update` only if the package lists
# lack it). Exit codes: 0 found (path on stdout); 77 none and not root, so it cannot
# install one; other codes are apt's.
set -euo pipefail
find() { command -v chromium || command -v chromium-browser || true; }
exe=$(find)
if [[ -z $exe ]]; then
    if [[ $(id -u) -ne 0 ]]; then
        echo "browser-check: no chromium and not root: install it first with" \
            "apt-get install -y --no-install-recommends chromium (or set CHROMIUM)" >&2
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
