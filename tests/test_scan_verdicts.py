"""Scans end to end on a tiny grid: known verdicts (paper sec. 4.3) on the
engine and on the numpy reference population (test ids "engine", "numpy"),
same seed => same verdicts, kill-and-resume, a Dask cluster of 2 workers
(engine), CLI errors. Modest LWD (300 walkers, 600 collisions) keeps the
file < 1 min."""
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from pybill.scans.islands import DetectSettings
from pybill.scans.runner import scan
from pybill.scans.store import read_results
from pybill.scans.summary import verdict_list
from population_kit import BACKENDS, engine

PAIRS = [(0.1, 4.0), (0.1, 13.0), (0.6, 1.6)]
DETECT = DetectSettings(walkers=300, collisions=600)
ARGS = ["--b", "0.1,0.6", "--c", "1.6,4,13", "--walkers", "300", "--collisions", "600", "--seed", "1",
        "--batch", "1", "--backend", "opencl"]
# the CLI grid also holds (0.1, 1.6), (0.6, 4), (0.6, 13)
CLI_PAIRS = [(b, c) for b in (0.1, 0.6) for c in (1.6, 4.0, 13.0)]
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCAN_BACKEND = {"engine": "opencl", "numpy": "numpy"}  # test id -> scan backend


def _key(rows):
    """Everything that must agree between runs (no timings)."""
    out = []
    for r in sorted(rows, key=lambda r: (r["b"], r["c"])):
        ev = r["evidence"]
        out.append((r["b"], r["c"], r["island"], r["period"], r["code"], r["trace"],
                    json.dumps(ev.get("orbits")), json.dumps(ev.get("clusters")), ev["lwd"].get("Lambda")))
    return out


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The engine scan every other test compares with."""
    engine()  # a clear failure when the engine is missing
    out = tmp_path_factory.mktemp("scan") / "ref.sqlite"
    rows, timing = scan(PAIRS, out, seed=1, detect=DETECT, batch=1, backend="opencl", progress=False)
    return rows, out


@pytest.mark.slow
@pytest.mark.parametrize("backend", BACKENDS)
def test_known_verdicts(backend, reference, tmp_path):
    if backend == "engine":
        rows, _ = reference
    else:
        rows, _ = scan(PAIRS, tmp_path / "numpy.sqlite", seed=1, detect=DETECT, batch=1, backend="numpy",
                       progress=False)
    assert {r["evidence"]["lwd"]["source"] for r in rows} == {SCAN_BACKEND[backend]}
    v = {(r["b"], r["c"]): r for r in rows}
    assert v[(0.6, 1.6)]["island"] and v[(0.6, 1.6)]["period"] == 2 and v[(0.6, 1.6)]["code"] == "lr"
    assert abs(v[(0.6, 1.6)]["trace"]) < 2
    isl = v[(0.1, 4.0)]
    assert isl["island"] and isl["period"] == 6 and abs(isl["trace"]) < 2  # paper: period 6
    assert sorted(isl["code"]) == sorted("bblrrl")
    ev = isl["evidence"]
    assert ev["island"]["area"]["area"] > 0 and ev["island"]["orbit"]["kind"] == "elliptic"
    assert ev["island"]["orbit"]["residual"] < 1e-10 and len(ev["island"]["orbit"]["points"]) == 6
    no = v[(0.1, 13.0)]
    assert not no["island"] and no["period"] is None and no["trace"] is None
    # c = 13 > c0(0.1) = 2.22: the walkers sit on the parabolic diametrical family
    assert no["evidence"]["c_above_c0"] and no["evidence"]["diametrical_fraction"] > 0.5
    assert "diametrical" in no["evidence"]["verdict"]
    # independent evidence: walkers regular in the islands, chaotic at c = 13
    assert ev["digits"]["median"] > 6 and no["evidence"]["digits"]["median"] < 4


@pytest.mark.parametrize("backend", ["engine"])  # the id names the population
def test_same_seed_same_verdicts(backend, reference, tmp_path):
    rows, _ = reference
    again, _ = scan(PAIRS, tmp_path / "again.sqlite", seed=1, detect=DETECT, batch=1, backend="opencl",
                    progress=False)
    assert _key(again) == _key(rows)


def _env():
    env = dict(os.environ, PYBILL_PROGRESS="0")
    env["PYTHONPATH"] = ROOT + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _count(path):
    try:
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=1)
        n = con.execute("SELECT COUNT(*) FROM results").fetchone()[0]
        con.close()
        return n
    except sqlite3.Error:
        return 0


@pytest.mark.parametrize("backend", ["engine"])  # the id names the population
def test_kill_and_resume_matches_uninterrupted(backend, reference, tmp_path):
    ref_rows, _ = reference
    out = tmp_path / "killed.sqlite"
    cmd = [sys.executable, "-m", "pybill", "scan", *ARGS, "--out", str(out), "--no-progress"]
    proc = subprocess.Popen(cmd, cwd=ROOT, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    t0 = time.time()
    while _count(out) < 2 and proc.poll() is None and time.time() - t0 < 120:
        time.sleep(0.05)
    assert proc.poll() is None, f"scan ended before it could be killed: {proc.stderr.read()}"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    n_killed = _count(out)
    assert 2 <= n_killed < len(CLI_PAIRS)
    # without --resume the partial store is refused, never overwritten
    r = subprocess.run(cmd, cwd=ROOT, env=_env(), capture_output=True, text=True)
    assert r.returncode == 2 and "--resume" in r.stderr and _count(out) == n_killed
    r = subprocess.run(cmd + ["--resume", "--json"], cwd=ROOT, env=_env(), capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    rows = read_results(out)
    assert len(rows) == len(CLI_PAIRS) == len({(x["b"], x["c"]) for x in rows})  # no duplicates
    js = json.loads(r.stdout)
    assert [(d["b"], d["c"]) for d in js] == sorted(CLI_PAIRS)
    assert js == verdict_list(rows)
    # same results as the uninterrupted run (batch = 1: the reference's tables are a subset)
    mine = [x for x in rows if (x["b"], x["c"]) in PAIRS]
    assert _key(mine) == _key(ref_rows)


@pytest.mark.parametrize("backend", ["engine"])  # the id names the population
def test_dask_two_workers_matches_local(backend, reference, tmp_path):
    import distributed
    ref_rows, _ = reference
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            rows, _ = scan(PAIRS, tmp_path / "dask.sqlite", seed=1, detect=DETECT, batch=1, backend="opencl",
                           scheduler=cluster.scheduler_address, progress=False)
            workers = client.run(lambda: os.getpid())
    assert len(workers) == 2
    assert _key(rows) == _key(ref_rows)


@pytest.mark.parametrize("extra,needle", [
    (["--b", "0.5:0.1:0.1", "--c", "4"], "inverted"),
    (["--b", "0.1:0.5:0.1", "--c", "4:3:0.5"], "inverted"),
    (["--b", "0", "--c", "4"], "outside (0, 1]"),
    (["--b", "1.5", "--c", "4"], "outside (0, 1]"),
    (["--b", "0.5", "--c", "0.9"], "< 1"),
    (["--b", "0.5", "--c", "4", "--alpha", "1"], "alpha < 0"),
])
def test_cli_bad_input(extra, needle, tmp_path):
    from pybill.cli.main import main
    import io
    import contextlib
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        rc = main(["scan", *extra, "--out", str(tmp_path / "x.sqlite"), "--backend", "numpy"])
    assert rc == 2 and needle in err.getvalue() and err.getvalue().count("\n") == 1
    assert not (tmp_path / "x.sqlite").exists()


@pytest.mark.parametrize("backend", ["engine"])  # the id names the population
def test_cli_corrupt_store_and_other_settings(backend, reference, tmp_path):
    from pybill.cli.main import main
    import io
    import contextlib
    bad = tmp_path / "bad.sqlite"
    bad.write_text("garbage, not SQLite")
    for flag in ([], ["--resume"], ["--overwrite"]):
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            rc = main(["scan", "--b", "0.1", "--c", "4", "--out", str(bad), *flag])
        assert rc == 2 and "not a pybill results store" in err.getvalue()
    assert bad.read_text() == "garbage, not SQLite"
    _, ref_path = reference
    before = ref_path.read_bytes()
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        rc = main(["scan", "--b", "0.1", "--c", "4", "--walkers", "301", "--collisions", "600",
                   "--batch", "1", "--backend", "opencl", "--out", str(ref_path), "--resume"])
    assert rc == 2 and "other settings" in err.getvalue() and "detect.walkers" in err.getvalue()
    assert ref_path.read_bytes() == before


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_default_scan_finds_the_papers_smallest_island_for_every_seed(seed, capsys, tmp_path):
    """`pybill scan --b 0.1 --c 6 --seed S` with the default settings (4000
    walkers x 500 collisions) finds the period-18 islands the paper shows at
    (0.1, 6) (sec. 4.3, fig:parabolic_vs_islands), for S = 1 to 5; a 'no
    island' verdict of the defaults would state the calibrated limit."""
    from pybill.cli.main import main
    assert main(["scan", "--b", "0.1", "--c", "6", "--seed", str(seed), "--json", "--quiet",
                 "--out", str(tmp_path / "s.sqlite")]) == 0
    (v,) = json.loads(capsys.readouterr().out)
    assert v["island"] and v["period"] == 18 and abs(v["trace"]) < 2
