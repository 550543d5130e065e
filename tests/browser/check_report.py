#!/usr/bin/env python3
"""Opens an HTML report (or a standalone SVG figure) from file:// in headless Chromium and checks it.

Drives Chromium over the DevTools protocol on a pipe (`--remote-debugging-pipe`: JSON
messages separated by NUL bytes on file descriptors 3 and 4), so it needs nothing beyond
the Python standard library (pyarrow only for `--rows ID=FILE.parquet`).

Checks, each failure reported as one line `FAIL <kind>: <detail>`:
  exception      an uncaught JavaScript exception (Runtime.exceptionThrown)
  console-error  console.error/assert, or a browser log entry of level error (a resource
                 that failed to load, a Content-Security-Policy violation)
  network        any request other than the report's own file:// URL
  figure         fewer figures than --figures, or a figure <svg> of zero size or with no
                 drawn content (empty getBBox)
  glyph          figure text whose glyph references resolve to nothing (empty getBBox)
  layout         two texts of a figure whose boxes overlap (by more than 1 px both ways),
                 or a text that reaches outside its figure (by more than 1 px)
  table          fewer tables than --tables, a table whose rows differ from its embedded
                 JSON, or from --rows ID=N (or ID=FILE.parquet: that table's row count)
  sort           after clicking a numeric column's header, its full values (data-v) are not
                 ascending (missing last); after a second click, not descending

Exit code 0 when no check failed (or, with --expect-failures, when exactly the listed kinds
failed: the checker's test of itself on a deliberately broken report), 1 otherwise, 77 when
no Chromium is found.
"""

import argparse
import fcntl
import json
import math
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

KINDS = ["exception", "console-error", "network", "figure", "glyph", "layout", "table", "sort"]

# Runs in the page after load; returns what the checks need (no judgement here except
# reading the DOM).
PROBE = r"""
(() => {
  const box = (el) => { try { const b = el.getBBox(); return [b.width, b.height]; }
                        catch (e) { return [0, 0]; } };
  const rect = (el) => { const r = el.getBoundingClientRect();
                         return [r.left, r.top, r.right, r.bottom]; };
  // a report's figures are <figure><svg> with texts as g[aria-label] (glyph outlines); a
  // standalone .svg file is one figure whose texts are <text> elements
  const standalone = document.documentElement.tagName.toLowerCase() === "svg";
  const holders = standalone ? [document.documentElement]
                             : Array.from(document.querySelectorAll("figure"));
  const figures = holders.map((f, k) => {
    const svg = standalone ? f : f.querySelector("svg");
    const id = standalone ? (document.title || "svg") : f.id;
    if (!svg) return { id: id, svg: false };
    const r = svg.getBoundingClientRect();
    const text = Array.from(svg.querySelectorAll(standalone ? "text" : "g[aria-label]"));
    const label = (g) => standalone ? g.textContent.trim() : g.getAttribute("aria-label");
    return {
      id: id, svg: true, width: r.width, height: r.height, content: box(svg),
      frame: rect(svg),
      shapes: svg.querySelectorAll("polyline,path,rect,circle,line,polygon").length,
      texts: text.length,
      emptyTexts: text.filter((g) => { const b = box(g); return !(b[0] > 0 && b[1] > 0); })
                      .map(label),
      boxes: text.map((g) => ({ label: label(g), rect: rect(g) }))
                 .filter((t) => t.rect[2] > t.rect[0] && t.rect[3] > t.rect[1]),
    };
  });
  const json = {};
  document.querySelectorAll('script[type="application/json"].table-data').forEach((s) => {
    json[s.dataset.table] = JSON.parse(s.textContent).rows.length;
  });
  const column = (t, c) => Array.from(t.tBodies[0].rows).map((tr) => {
    const td = tr.cells[c];
    return td.hasAttribute("data-null") ? null : td.getAttribute("data-v");
  });
  const tables = Array.from(document.querySelectorAll("table.sortable")).map((t) => {
    const heads = Array.from(t.tHead.rows[0].cells);
    const sorts = [];
    heads.forEach((th, c) => {
      const type = th.getAttribute("data-type");
      if (type !== "number" && type !== "integer") return;
      th.click();
      const up = column(t, c);
      th.click();
      const down = column(t, c);
      sorts.push({ column: th.firstChild.textContent, up: up, down: down });
    });
    return { id: t.id, rows: t.tBodies[0].rows.length, json: json[t.id], sorts: sorts };
  });
  return JSON.stringify({ figures: figures, tables: tables, title: document.title });
})()
"""


class Browser:
    """Chromium with the DevTools protocol on a pipe."""

    def __init__(self, exe, profile):
        self.log = open(os.path.join(profile, "chromium.log"), "w+b")
        to_child_r, self.to_child_w = os.pipe()
        self.from_child_r, from_child_w = os.pipe()

        def fds():  # in the child: the pipe ends as fds 3 and 4, inheritable
            a = fcntl.fcntl(to_child_r, fcntl.F_DUPFD, 10)
            b = fcntl.fcntl(from_child_w, fcntl.F_DUPFD, 10)
            os.dup2(a, 3)
            os.dup2(b, 4)

        args = [exe, "--headless", "--remote-debugging-pipe", f"--user-data-dir={profile}",
                "--no-first-run", "--no-default-browser-check", "--disable-extensions",
                "--disable-gpu", "--disable-dev-shm-usage", "--disable-background-networking",
                "--disable-component-update", "--disable-sync", "--mute-audio",
                "--window-size=1400,1000", "about:blank"]
        if os.geteuid() == 0:
            args.insert(1, "--no-sandbox")  # Chromium refuses to run as root with its sandbox
        # close_fds=False: subprocess would close fds 3 and 4 after preexec_fn
        self.proc = subprocess.Popen(args, preexec_fn=fds, close_fds=False,
                                     stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=self.log)
        os.close(to_child_r)
        os.close(from_child_w)
        self.buf = b""
        self.next_id = 0
        self.events = []

    def _read_message(self, deadline):
        while b"\0" not in self.buf:
            if time.monotonic() > deadline:
                raise TimeoutError("no answer from Chromium")
            chunk = os.read(self.from_child_r, 1 << 16)
            if not chunk:
                self.log.seek(0)
                err = self.log.read().decode(errors="replace")[-2000:]
                raise RuntimeError(f"Chromium closed the pipe: {err}")
            self.buf += chunk
        msg, self.buf = self.buf.split(b"\0", 1)
        return json.loads(msg)

    def call(self, method, params=None, session=None, timeout=30):
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self.to_child_w, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            m = self._read_message(deadline)
            if m.get("id") == self.next_id:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m.get("result", {})
            self.events.append(m)

    def wait_event(self, method, timeout=30):
        deadline = time.monotonic() + timeout
        for m in self.events:
            if m.get("method") == method:
                return m
        while True:
            m = self._read_message(deadline)
            self.events.append(m)
            if m.get("method") == method:
                return m

    def close(self):
        try:
            self.call("Browser.close", timeout=5)
        except Exception:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.log.close()


def find_chromium(given):
    for c in [given, "chromium", "chromium-browser", "google-chrome"]:
        if c and shutil.which(c):
            return shutil.which(c)
    return None


def parquet_rows(path):
    import pyarrow.parquet as pq  # only for --rows ID=FILE.parquet

    return pq.ParquetFile(path).metadata.num_rows


def ordered(values, descending):
    """Whether data-v values are sorted (numerically), missing (None or NaN) last."""
    nums = [None if v is None or math.isnan(float(v)) else float(v) for v in values]
    present = [v for v in nums if v is not None]
    n = len(present)
    if nums[:n] != present:  # a missing value before a present one
        return False
    pairs = zip(present, present[1:])
    return all(a >= b for a, b in pairs) if descending else all(a <= b for a, b in pairs)


def layout(fig, tol=1.0):
    """The overlapping pairs of texts of a figure and its texts outside it, as lines."""
    found = []
    boxes = fig["boxes"]
    x0, y0, x1, y1 = fig["frame"]
    for t in boxes:
        a = t["rect"]
        if a[0] < x0 - tol or a[1] < y0 - tol or a[2] > x1 + tol or a[3] > y1 + tol:
            found.append(f"text {t['label']!r} reaches outside the figure "
                         f"({a[0] - x0:.0f},{a[1] - y0:.0f})–({a[2] - x0:.0f},{a[3] - y0:.0f}) "
                         f"of {x1 - x0:.0f}x{y1 - y0:.0f}")
    for i, t in enumerate(boxes):
        a = t["rect"]
        for u in boxes[i + 1:]:
            b = u["rect"]
            w = min(a[2], b[2]) - max(a[0], b[0])
            h = min(a[3], b[3]) - max(a[1], b[1])
            if w > tol and h > tol:
                found.append(f"texts {t['label']!r} and {u['label']!r} overlap "
                             f"({w:.0f}x{h:.0f} px at {max(a[0], b[0]) - x0:.0f},"
                             f"{max(a[1], b[1]) - y0:.0f})")
    return found


def check(report, args):
    """Loads the report and returns (failures, facts)."""
    url = pathlib.Path(report).resolve().as_uri()
    failures = []
    with tempfile.TemporaryDirectory(prefix="kirchhoff-chromium-") as profile:
        started = time.monotonic()
        b = Browser(args.chromium, profile)
        try:
            targets = b.call("Target.getTargets")["targetInfos"]
            page = next(t for t in targets if t["type"] == "page")
            session = b.call("Target.attachToTarget",
                             {"targetId": page["targetId"], "flatten": True})["sessionId"]
            for domain in ["Page", "Runtime", "Log", "Network"]:
                b.call(f"{domain}.enable", session=session)
            b.events.clear()  # about:blank's own events
            b.call("Page.navigate", {"url": url}, session=session)
            b.wait_event("Page.loadEventFired")
            probe = b.call("Runtime.evaluate", {"expression": PROBE, "returnByValue": True},
                           session=session)
            if "exceptionDetails" in probe:
                failures.append(("exception", f"the probe failed: {probe['exceptionDetails']}"))
                facts = {"figures": [], "tables": []}
            else:
                facts = json.loads(probe["result"]["value"])
            # let late console messages and requests arrive
            b.call("Runtime.evaluate", {"expression": "1"}, session=session)
            facts["seconds"] = time.monotonic() - started
        finally:
            b.close()
    for e in b.events:
        m, p = e.get("method"), e.get("params", {})
        if m == "Runtime.exceptionThrown":
            d = p["exceptionDetails"]
            failures.append(("exception", d.get("exception", {}).get("description", d["text"])))
        elif m == "Runtime.consoleAPICalled" and p["type"] in ("error", "assert"):
            text = " ".join(str(a.get("value", a.get("description", ""))) for a in p["args"])
            failures.append(("console-error", f"console.{p['type']}: {text}"))
        elif m == "Log.entryAdded" and p["entry"]["level"] == "error":
            failures.append(("console-error", f"{p['entry']['source']}: {p['entry']['text']}"))
        elif m == "Network.requestWillBeSent" and p["request"]["url"] != url:
            failures.append(("network", p["request"]["url"][:200]))

    figs = facts["figures"]
    if len(figs) < args.figures:
        failures.append(("figure", f"{len(figs)} figures, expected at least {args.figures}"))
    for f in figs:
        if not f["svg"]:
            failures.append(("figure", f"{f['id']}: no <svg>"))
            continue
        if not (f["width"] > 0 and f["height"] > 0):
            failures.append(("figure", f"{f['id']}: laid out at {f['width']}x{f['height']}"))
        if not (f["content"][0] > 0 and f["content"][1] > 0) or f["shapes"] == 0:
            failures.append(("figure", f"{f['id']}: nothing drawn (bbox {f['content']})"))
        failures += [("layout", f"{f['id']}: {d}") for d in layout(f)]
        if f["emptyTexts"]:
            failures.append(("glyph", f"{f['id']}: {len(f['emptyTexts'])} of {f['texts']} "
                             f"texts draw nothing, e.g. {f['emptyTexts'][:3]}"))
    tables = {t["id"]: t for t in facts["tables"]}
    if len(tables) < args.tables:
        failures.append(("table", f"{len(tables)} tables, expected at least {args.tables}"))
    for t in tables.values():
        if t["json"] != t["rows"]:
            failures.append(("table", f"{t['id']}: {t['rows']} rows shown, JSON has {t['json']}"))
        for s in t["sorts"]:
            if not ordered(s["up"], False):
                failures.append(("sort", f"{t['id']}.{s['column']}: not ascending: {s['up'][:8]}"))
            if not ordered(s["down"], True):
                failures.append(("sort", f"{t['id']}.{s['column']}: not descending"))
    for spec in args.rows:
        tid, _, n = spec.partition("=")
        expected = parquet_rows(n) if n.endswith(".parquet") else int(n)
        if tid not in tables:
            failures.append(("table", f"{tid}: missing"))
        elif tables[tid]["rows"] != expected:
            failures.append(("table", f"{tid}: {tables[tid]['rows']} rows, expected {expected}"))
    return failures, facts


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("report")
    ap.add_argument("--chromium", default=os.environ.get("CHROMIUM"))
    ap.add_argument("--figures", type=int, default=0, help="at least this many figures")
    ap.add_argument("--tables", type=int, default=0, help="at least this many sortable tables")
    ap.add_argument("--rows", action="append", default=[], metavar="ID=N|ID=FILE.parquet")
    ap.add_argument("--expect-failures", default=None, metavar="KIND,…",
                    help="succeed only if exactly these kinds of check fail")
    args = ap.parse_args()
    args.chromium = find_chromium(args.chromium)
    if not args.chromium:
        print("check_report: no Chromium found (apt-get install -y --no-install-recommends "
              "chromium, as root; or set CHROMIUM)", file=sys.stderr)
        return 77
    if not pathlib.Path(args.report).is_file():
        print(f"check_report: {args.report}: no such file", file=sys.stderr)
        return 1
    failures, facts = check(args.report, args)
    prefix = "  expected: " if args.expect_failures is not None else ""
    for kind, detail in failures:
        print(f"{prefix}FAIL {kind}: {detail}")
    name = pathlib.Path(args.report).name
    summary = (f"{len(facts['figures'])} figures, "
               + ", ".join(f"{t['id']} {t['rows']} rows ({len(t['sorts'])} columns sorted)"
                           for t in facts["tables"])
               + f"; {facts.get('seconds', 0):.2f} s in Chromium")
    if args.expect_failures is not None:
        expected = {k for k in args.expect_failures.split(",") if k}
        unknown = expected - set(KINDS)
        found = {k for k, _ in failures}
        if unknown or found != expected:
            print(f"check_report: {name}: expected failures {sorted(expected)}, "
                  f"found {sorted(found)}", file=sys.stderr)
            return 1
        print(f"check_report: {name}: fails as expected ({', '.join(sorted(found))})")
        return 0
    if failures:
        print(f"check_report: {name}: {len(failures)} checks failed", file=sys.stderr)
        return 1
    print(f"check_report: {name}: ok: {summary}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
