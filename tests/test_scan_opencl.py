"""The OpenCL scan path (engine LWD + engine analysis orbits): known
verdicts on a small grid, a table's verdict independent of its batch (bit
for bit), and the multi-period Newton equal to the per-period one."""
import json

import numpy as np
import pytest

from pybill.geometry import squash
from pybill.orbits.newton import newton
from pybill.scans.islands import DetectSettings
from pybill.orbits.newton_multi import newton_multi
from pybill.scans.runner import scan

PAIRS = [(0.1, 4.0), (0.1, 13.0), (0.6, 1.6)]
DETECT = DetectSettings(walkers=400, collisions=1000)


def _key(r):
    ev = r["evidence"]
    return (r["b"], r["c"], r["island"], r["period"], r["code"], r["trace"], json.dumps(ev["orbits"]),
            json.dumps(ev["clusters"]), ev["lwd"]["Lambda"], ev["lwd"]["ess_min"], json.dumps(ev["digits"]))


@pytest.fixture(scope="module")
def batched(tmp_path_factory):
    out = tmp_path_factory.mktemp("ocl") / "b.sqlite"
    rows, timing = scan(PAIRS, out, seed=1, detect=DETECT, batch=3, backend="opencl", progress=False)
    return {(r["b"], r["c"]): r for r in rows}, timing


@pytest.mark.slow
def test_opencl_known_verdicts(batched):
    v, timing = batched
    assert timing["tables"] == 3 and timing["advance"] > 0
    isl = v[(0.1, 4.0)]
    assert isl["island"] and isl["period"] == 6 and abs(isl["trace"]) < 2  # paper: period 6
    assert sorted(isl["code"]) == sorted("bblrrl")
    assert isl["evidence"]["island"]["area"]["area"] > 0 and isl["evidence"]["digits"]["median"] > 6
    assert isl["evidence"]["lwd"]["source"] == "opencl"
    mixed = v[(0.6, 1.6)]
    assert mixed["island"] and mixed["period"] == 2 and mixed["code"] == "lr" and abs(mixed["trace"]) < 2
    no = v[(0.1, 13.0)]
    assert not no["island"] and no["evidence"]["c_above_c0"] and no["evidence"]["diametrical_fraction"] > 0.5
    assert no["evidence"]["digits"]["median"] < 4


@pytest.mark.slow
def test_opencl_table_alone_equals_in_batch(batched, tmp_path):
    v, _ = batched
    alone, _ = scan([(0.1, 4.0)], tmp_path / "a.sqlite", seed=1, detect=DETECT, batch=1, backend="opencl",
                    progress=False)
    assert _key(alone[0]) == _key(v[(0.1, 4.0)])
    # resuming with another batch size is accepted (the batch is not a setting) and keeps the rows
    rows, T = scan(PAIRS, tmp_path / "a.sqlite", seed=1, detect=DETECT, batch=2, backend="opencl",
                   mode="resume", progress=False, max_batches=1)
    got = {(r["b"], r["c"]): r for r in rows}
    assert _key(got[(0.1, 4.0)]) == _key(v[(0.1, 4.0)])
    assert (0.1, 13.0) in got and _key(got[(0.1, 13.0)]) == _key(v[(0.1, 13.0)])


@pytest.mark.slow
def test_pipelined_scan_runs_the_analysis_launches_between_the_lwds(batched, tmp_path, monkeypatch):
    """The pipelined scan (one device) gives the rows of the sequential one,
    and the launch-heavy part of batch i's analysis is over before the LWD of
    batch i + 1 starts (its short launches never queue behind the LWD's)."""
    import pybill.scans.runner as runner
    v, _ = batched
    events = []
    real_lwd, real_an = runner.lwd_stage, runner.analysis_stage

    def lwd(pairs, *a, **k):
        events.append(("lwd", pairs[0]))
        return real_lwd(pairs, *a, **k)

    def an(staged, *a, **k):
        done = a[4] if len(a) > 4 else k.get("launches_done")
        a = a[:4] + (lambda: (events.append(("launched", staged[0][0])), done()),)
        return real_an(staged, *a, **k)

    monkeypatch.setattr(runner, "lwd_stage", lwd)
    monkeypatch.setattr(runner, "analysis_stage", an)
    rows, _ = scan(PAIRS, tmp_path / "p.sqlite", seed=1, detect=DETECT, batch=1, backend="opencl", progress=False,
                   pipeline=True)
    firsts = sorted(PAIRS)
    assert events == [("lwd", firsts[0])] + [e for i in range(1, 3) for e in
                                             (("launched", firsts[i - 1]), ("lwd", firsts[i]))] + \
        [("launched", firsts[2])]
    assert sorted(_key(r) for r in rows) == sorted(_key(r) for r in v.values())


def test_newton_multi_equals_newton():
    t = squash(0.1, 4.0)
    rng = np.random.default_rng(3)
    k = rng.random(12) * t.perimeter
    p = rng.uniform(-0.9, 0.9, 12)
    n = np.array([1, 2, 6, 6, 3, 2, 12, 6, 4, 2, 6, 1])
    m = newton_multi(t, k, p, n, max_iter=12)
    for q in np.unique(n):
        sel = n == q
        r = newton(t, k[sel], p[sel], int(q), max_iter=12)
        assert np.array_equal(r.k, m.k[sel]) and np.array_equal(r.p, m.p[sel])
        assert np.array_equal(r.converged, m.converged[sel])
    assert m.converged.any()
    with pytest.raises(ValueError, match="periods"):
        newton_multi(t, k, p, n[:3])


def test_engine_newton_and_jacobian_agree_with_reference():
    from pybill.engine import Engine
    from pybill.orbits.periodic import orbit_data
    from pybill.orbits.engine_newton import engine_jacobian, engine_newton
    eng = Engine()
    tabs = [squash(0.1, 4.0), squash(0.6, 1.6)]
    rng = np.random.default_rng(1)
    k = np.r_[rng.random(4) * tabs[0].perimeter, rng.random(4) * tabs[1].perimeter]
    p = rng.uniform(-0.9, 0.9, 8)
    tix = np.repeat([0, 1], 4)
    for n in (1, 2, 5):
        Kn, Pn, J = engine_jacobian(eng, tabs, tix, k, p, n)
        for t in (0, 1):
            d = orbit_data(tabs[t], k[tix == t], p[tix == t], n)
            assert np.max(np.abs(Kn[tix == t] - d["K"][-1])) < 1e-12
            assert np.max(np.abs(J[tix == t] - d["J"])) < 1e-10 * np.max(np.abs(d["J"]))
    # Newton from near isolated periodic points: the engine refiner lands where the reference does
    from pybill.scans.islands import reference_newton
    tix = np.repeat([0, 1], 40)
    k = rng.random(80) * np.array([t.perimeter for t in tabs])[tix]
    p = rng.uniform(-0.9, 0.9, 80)
    n = np.where(tix == 0, 6, 2)
    k0, p0, c0 = reference_newton(tabs, tix, k, p, n, max_iter=30)
    # (period-2 points have p = 0; on (0.1, 4) they form the diametrical family: not isolated)
    keep = c0 & ((tix == 1) | (np.abs(p0) > 0.05))
    assert keep[tix == 1].any() and keep[tix == 0].any()
    kk, pp, tt, nn = k0[keep] + 1e-5, p0[keep] - 1e-5, tix[keep], n[keep]
    ref = reference_newton(tabs, tt, kk, pp, nn, max_iter=12)
    got = engine_newton(eng)(tabs, tt, kk, pp, nn, max_iter=12)
    assert ref[2].all() and got[2].all()
    assert np.max(np.abs(ref[0] - got[0])) < 1e-10 and np.max(np.abs(ref[1] - got[1])) < 1e-10
