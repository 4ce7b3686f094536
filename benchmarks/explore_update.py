"""How long the explorer's page takes to update after a change, on the paper's robot.

Two measurements side by side in one run:

* in process: :meth:`frictionwrench.explore.Explorer.view` (the library's calls: the maxima of the
  three scenarios, mu_crit, the grid over the torque ellipse, the chosen torque) and
  :meth:`frictionwrench.explore.page.Page.update` (that plus the drawing and every Bokeh model the
  page changes), per kind of change, over seeded random changes;
* in the browser: ``frictionwrench explore`` in a child process and headless Chromium (software
  rendering, as CI runs it); a joint slider's value is set as a drag sets it, and the time runs
  until the page shows the new posture's numbers and has painted the next frame. The browser's CPU
  time per change is measured too (its processes' user + system time), which the machine's other
  work disturbs less than the wall time.

    python benchmarks/explore_update.py [--changes 40] [--browser-changes 30]

writes ``benchmarks/results/explore_update.md``.
"""

import argparse
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine_report, publish, revision  # noqa: E402

import frictionwrench as fw  # noqa: E402
from frictionwrench.explore import Explorer  # noqa: E402
from frictionwrench.explore.browser import DEEP_JS, ExploreServer, chromium_driver, chromium_paths, wait_for  # noqa: E402
from frictionwrench.explore.page import build_page  # noqa: E402

#: set slider ``name`` to ``value`` in the browser and resolve, after the page shows the new joints
#: and has painted the next frame, with the milliseconds that took
MEASURE_JS = DEEP_JS + """
const [name, value, joints, done] = arguments;
const slider = Bokeh.documents[0].get_model_by_name(name);
const t0 = performance.now();
slider.value = value;
(function poll() {
  const s = deep(document, '#settings');
  if (s && s.dataset.joints === joints) {
    requestAnimationFrame(() => requestAnimationFrame(() => done(performance.now() - t0)));
  } else { setTimeout(poll, 1); }
})();
"""


def stats(ms):
    ms = np.asarray(ms, dtype=float)
    return f"{np.median(ms):.1f} / {np.percentile(ms, 90):.1f} / {ms.max():.1f}"


def in_process(n, rng):
    """Per kind of change: the times (ms) of Explorer.view from a fresh cache, then of Page.update with
    those numbers cached (the page's own work: the drawing, the table, the JSON, the Bokeh models)."""
    problem = fw.load_problem("reyes2017")
    explorer = Explorer(problem, "reyes2017")
    page = build_page(explorer)                                      # compiles what the first view needs
    lo, hi = explorer.limits
    kinds = {
        "joint angle (a new posture)": lambda s: replace(s, joints_deg=tuple(np.round(rng.uniform(lo, hi)))),
        "mu_s": lambda s: replace(s, mu=float(np.round(rng.uniform(0.0, 0.3), 3))),
        "scenario": lambda s: replace(s, scenario=int(rng.integers(1, 4))),
        "torque direction": lambda s: replace(s, direction_deg=float(np.round(rng.uniform(0, 360), 1))),
        "joint angle with mu_o = 0.3": lambda s: replace(s, joints_deg=tuple(np.round(rng.uniform(lo, hi))),
                                                        mu_object=0.3),
    }
    out = {}
    for kind, change in kinds.items():
        view_ms, page_ms = [], []
        for _ in range(n):
            if kind != "torque direction":    # every change computes its numbers; a direction reuses the posture's
                explorer.clear()
            settings = change(explorer.defaults(direction_deg=45.0))
            t0 = time.perf_counter()
            explorer.view(settings)
            view_ms.append(1e3 * (time.perf_counter() - t0))
            page.settings, page.view = settings, None
            t0 = time.perf_counter()
            page.update()
            page_ms.append(1e3 * (time.perf_counter() - t0))
        out[kind] = (view_ms, page_ms)
    return out


def cpu_seconds(pid):
    """User + system CPU seconds of process ``pid`` and all its descendants (Linux /proc)."""
    children, total, tick = {}, 0.0, os.sysconf("SC_CLK_TCK")
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                fields = open(f"/proc/{entry}/stat").read().rsplit(")", 1)[1].split()
                children.setdefault(int(fields[1]), []).append(int(entry))
            except OSError:
                pass
    stack = [pid]
    while stack:
        p = stack.pop()
        try:
            fields = open(f"/proc/{p}/stat").read().rsplit(")", 1)[1].split()
            total += (int(fields[11]) + int(fields[12])) / tick
        except OSError:
            pass
        stack += children.get(p, [])
    return total


def in_browser(n, rng):
    """Wall times (ms) from a slider's change to the painted update, and the browser's CPU (ms)."""
    wall, cpu = [], []
    with ExploreServer("--problem", "reyes2017") as server:
        driver = chromium_driver()
        try:
            driver.set_script_timeout(120)
            driver.get(server.url)
            wait_for(lambda: driver.execute_script(DEEP_JS + "return deep(document, '#settings') !== null"),
                     what="the page")
            joints = [-135.0, -135.0]
            for k in range(n + 2):                                       # the first two warm the page
                i = k % 2
                joints[i] = float(rng.integers(-135, 136))
                text = ",".join(f"{v:g}" for v in joints)
                pid = driver.service.process.pid
                c0 = cpu_seconds(pid)
                ms = driver.execute_async_script(MEASURE_JS, f"phi_{i + 1}", joints[i], text)
                time.sleep(0.2)                                          # the browser's work after the frame
                if k >= 2:
                    wall.append(ms)
                    cpu.append(1e3 * (cpu_seconds(pid) - c0))
        finally:
            driver.quit()
    return wall, cpu


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--changes", type=int, default=40, help="changes of each kind in process")
    parser.add_argument("--browser-changes", type=int, default=30, help="joint changes in the browser")
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    rng = np.random.default_rng(27)
    load0 = os.getloadavg()[0]
    timings = in_process(args.changes, rng)
    browser = in_browser(args.browser_changes, rng) if chromium_paths() else None
    load1 = os.getloadavg()[0]
    lines = ["# The explorer's update time (`python benchmarks/explore_update.py`)", "",
             f"The paper's robot (`reyes2017`), revision {revision(Path(__file__).parent.parent)}. Milliseconds "
             "per change: median / 90th percentile / largest.", "",
             f"In process, {args.changes} seeded random changes of each kind from the paper's example posture, "
             "each from an empty cache but the torque direction's:", "",
             "| change | Explorer.view: the library's calls | the page's own work (Page.update, numbers cached) "
             "| both |", "|---|---|---|---|"]
    lines += [f"| {kind} | {stats(v)} | {stats(p)} | {stats(np.add(v, p))} |" for kind, (v, p) in timings.items()]
    lines += ["", "A torque direction reuses the posture's numbers (cached): its change solves one torque."]
    if browser is None:
        lines += ["", "In the browser: not measured (no chromium and chromium-driver on this machine)."]
    else:
        wall, cpu = browser
        lines += ["", f"In headless Chromium (software rendering), {args.browser_changes} joint-slider changes to random "
                  "postures through `frictionwrench explore`: from the slider's change to the painted update, and "
                  "the browser's CPU time per change (its processes' user + system time, less disturbed by the "
                  "machine's other work):", "",
                  "| measured | ms: median / 90th percentile / largest |", "|---|---|",
                  f"| slider to painted update (wall) | {stats(wall)} |", f"| browser CPU per change | {stats(cpu)} |"]
    lines += ["", machine_report(("numpy", "scipy", "numba", "bokeh", "selenium")) +
              f"; load average {load0:.1f} at the start, {load1:.1f} at the end (the machine is shared)"]
    publish(lines, "explore_update", write=not args.no_write)


if __name__ == "__main__":
    main()
