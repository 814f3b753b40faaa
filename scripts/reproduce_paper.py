"""Regenerate every figure of the paper into figures/ by running the
scripts/fig_*.py scripts (each takes --out and --quick), with a progress bar.

    python scripts/reproduce_paper.py            # full resolution (the parameter scan is long)
    python scripts/reproduce_paper.py --quick    # fast low-resolution pass
    python scripts/reproduce_paper.py --only fig_bc,fig_parameter_space

The paper's figures and the scripts expected for them are listed in FIGURES;
any other scripts/fig_*.py is run too. A missing script or a failing one is
reported (with its stderr tail) and the others still run; the exit status is
1 if any failed or is missing.
"""
import argparse
import glob
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from pybill.util.progress import progress  # noqa: E402

#: paper label -> script stem (scripts/<stem>.py writes figures/<stem>.png)
FIGURES = {
    "f:bc": "fig_bc", "f:quasi": "fig_quasi", "f:2per_stab": "fig_2per_stab", "f:param": "fig_param",
    "f:orbits": "fig_orbits", "f:doubling": "fig_doubling", "f:stab": "fig_stab", "fig:mixed": "fig_mixed",
    "fig:parabolic_vs_islands": "fig_parabolic_vs_islands",
    "fig:parabolic_and_ergodic": "fig_parabolic_and_ergodic",
    "fig:parabolic_and_ergodic2": "fig_parabolic_and_ergodic2",
    "fig:parameter_space": "fig_parameter_space",
}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fast low-resolution pass")
    ap.add_argument("--out-dir", default=os.path.join(ROOT, "figures"))
    ap.add_argument("--only", default=None, help="comma list of script stems")
    ap.add_argument("--timeout", type=float, default=None, help="seconds per script")
    a = ap.parse_args(argv)
    found = {os.path.splitext(os.path.basename(p))[0]: p
             for p in sorted(glob.glob(os.path.join(ROOT, "scripts", "fig_*.py")))}
    stems = list(dict.fromkeys(list(FIGURES.values()) + sorted(found)))
    if a.only:
        stems = [s for s in a.only.split(",") if s]
    label = {v: k for k, v in FIGURES.items()}
    os.makedirs(a.out_dir, exist_ok=True)
    report, bad = [], 0
    for stem in progress(stems, desc="figures", enabled=None):
        name = f"{label.get(stem, '(extra)'):28s} {stem}"
        if stem not in found:
            report.append(f"MISSING  {name}: scripts/{stem}.py not written yet")
            bad += 1
            continue
        out = os.path.join(a.out_dir, f"{stem}.png")
        cmd = [sys.executable, found[stem], "--out", out] + (["--quick"] if a.quick else [])
        t0 = time.perf_counter()
        try:
            r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=a.timeout,
                               env=dict(os.environ, PYBILL_PROGRESS="0", MPLBACKEND="Agg"))
            ok, tail = r.returncode == 0, r.stderr.strip().splitlines()[-3:]
        except subprocess.TimeoutExpired:
            ok, tail = False, [f"timed out after {a.timeout} s"]
        dt = time.perf_counter() - t0
        if ok:
            report.append(f"ok       {name}: {os.path.relpath(out, ROOT)} ({dt:.1f} s)")
        else:
            bad += 1
            report.append(f"FAILED   {name} ({dt:.1f} s): " + " | ".join(tail))
    print("\n".join(report))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
