"""The adaptive atlas (pybill.scans.atlas, pybill scan --adaptive): brackets
of c-hat(b) from certified islands, bisection to the tolerance, islands
above c-hat listed, resume, and one real run."""
import json

import pytest

from pybill.cli.main import main
from pybill.scans import atlas as at


def _row(b, c, island, certified=True, failed=""):
    ev = {} if not island else {"certificate": {"certified": certified, "failed": failed}}
    return {"b": b, "c": c, "island": island, "period": 2 if island else None, "code": "lr" if island else None,
            "trace": -1.0 if island else None, "evidence": ev}


def test_tolerance_is_absolute_then_relative():
    assert at.tolerance(3.0) == 0.05 and at.tolerance(10.0) == pytest.approx(0.05)
    assert at.tolerance(40.0) == pytest.approx(0.2)


def test_brackets_take_the_largest_certified_island_and_list_the_rest():
    rows = [_row(0.3, 2.0, True), _row(0.3, 4.0, True), _row(0.3, 6.0, False), _row(0.3, 8.0, True, False,
            "touching a joint"), _row(0.3, 10.0, False),
            _row(0.9, 2.0, False), _row(0.9, 3.0, False)]
    b3, b9 = at.brackets(rows)
    assert (b3["lo"], b3["hi"], b3["done"]) == (4.0, 6.0, False)
    assert b3["reappear"] == [{"c": 8.0, "period": 2, "code": "lr", "reason": "touching a joint"}]
    assert b3["uncertified"] == b3["reappear"]
    assert (b9["lo"], b9["hi"], b9["done"]) == (None, 2.0, True)
    assert at.brackets([_row(0.3, 4.0, True), _row(0.3, 4.1, False)])[0]["done"]


class FakeStore:
    """A scan whose verdict is 'island' exactly below c_true(b) (and at the
    islands listed in extra), every island certified except those in bad."""

    def __init__(self, c_true, extra=(), bad=()):
        self.c_true, self.extra, self.bad = c_true, set(extra), set(bad)
        self.rows, self.calls = {}, []

    def scan(self, pairs, out, *, mode, extend, **kw):
        self.calls.append((list(pairs), mode))
        for b, c in pairs:
            if (b, c) not in self.rows:
                isl = c < self.c_true[b] or (b, c) in self.extra
                self.rows[(b, c)] = _row(b, c, isl)
                self.rows[(b, c)]["evidence"] = {}
        return list(self.rows.values()), {}

    def certify(self, out, rows, progress=None):
        for r in rows:
            if r["island"] and "certificate" not in r["evidence"]:
                ok = (r["b"], r["c"]) not in self.bad
                r["evidence"]["certificate"] = {"certified": ok, "failed": "" if ok else "no convergence"}


def test_the_bisection_brackets_c_hat_within_the_tolerance(tmp_path):
    fake = FakeStore({0.3: 7.3, 0.9: 23.71}, extra=[(0.9, 36.0)], bad=[(0.9, 36.0)])
    out = str(tmp_path / "a.sqlite")
    br, rows, rounds = at.atlas("0.3,0.9", "2:40:2", out, scan_fn=fake.scan, certify_fn=fake.certify,
                                continuation=False)
    assert {(r["b"], r["c"]) for r in rows} == set(fake.rows) and len(rows) > 2 * 20
    b3, b9 = br
    assert b3["lo"] < 7.3 <= b3["hi"] and b3["hi"] - b3["lo"] <= 0.1
    assert b9["lo"] < 23.71 <= b9["hi"] and b9["hi"] - b9["lo"] <= 2 * 0.005 * b9["hi"]
    assert b9["reappear"] == [{"c": 36.0, "period": 2, "code": "lr", "reason": "no convergence"}]
    assert rounds == len(fake.calls) - 1 and 3 <= rounds <= 8
    assert all(len(p) <= 2 for p, _ in fake.calls[1:])   # one table per b per round
    # resumed: nothing left to bisect, one scan of the grid (all stored) and no round
    fake.calls.clear()
    (tmp_path / "a.sqlite").write_bytes(b"")
    br2, _, rounds2 = at.atlas("0.3,0.9", "2:40:2", out, scan_fn=fake.scan, certify_fn=fake.certify,
                               continuation=False)
    assert rounds2 == 0 and br2 == br and fake.calls[0][1] == "resume"
    doc = at.atlas_json(br, stamp={"seed": 1})
    assert doc["seed"] == 1 and doc["c_hat"][0] == {"b": 0.3, "lo": b3["lo"], "hi": b3["hi"]}
    assert doc["reappear"] == [{"b": 0.9, "c": 36.0, "period": 2, "code": "lr", "reason": "no convergence"}]


def test_bad_tolerances_name_the_value(tmp_path):
    with pytest.raises(ValueError, match="abs_tol=0"):
        at.atlas("0.3", "2", str(tmp_path / "a.sqlite"), abs_tol=0)


def test_adaptive_cli_on_one_table_column(tmp_path, capsys):
    """b = 0.6 from c = 6.5, 7, 7.5 (the paper grid has its last island near 7): a certified island at the
    lower end of a bracket of at most 0.1, the atlas file, its figure on a log-c axis."""
    out, js, png = tmp_path / "a.sqlite", tmp_path / "atlas.json", tmp_path / "atlas.png"
    assert main(["scan", "--b", "0.6", "--c", "6,7,8", "--adaptive", "--atlas", str(js), "--plot", str(png),
                 "--out", str(out), "--quiet"]) == 0
    doc = json.loads(js.read_text())
    (x,) = doc["c_hat"]
    assert x["b"] == 0.6 and x["lo"] is not None and x["hi"] is not None and x["hi"] - x["lo"] <= 0.1 + 1e-9
    assert doc["command"].startswith("pybill scan --b 0.6 --c 6,7,8") and doc["rounds"] >= 1
    assert png.stat().st_size > 5000
    from pybill.scans.store import read_results
    rows = {r["c"]: r for r in read_results(str(out))}
    if not doc["continued"] or not doc["continued"][0]["is_lo"]:
        assert rows[x["lo"]]["island"] and rows[x["lo"]]["evidence"]["certificate"]["certified"]
    else:  # a certified island of the scan, followed upward in c by continuation and certified at lo
        (ext,) = doc["continued"]
        assert ext["c"] == x["lo"] and rows[ext["from"]]["evidence"]["certificate"]["certified"]
        assert ext["from"] < x["lo"] and ext["end"] >= x["lo"]
    assert "b=0.6    c-hat in (" in capsys.readouterr().out
    assert main(["scan", "--b", "0.6", "--c", "6", "--atlas", str(js), "--out", str(tmp_path / "b.sqlite")]) == 2


@pytest.mark.slow
def test_continuation_finds_the_certified_island_the_scan_missed():
    """The period-9 island of b = 0.1 that the scan last certified at c = 8.3125
    stays elliptic up to c = 8.640 (period doubling: trace -> -2); the atlas
    certifies it at 8.639, and an independent certificate of the table read
    exactly (pybill certify's path) agrees; just above the end it is a flip saddle."""
    from pybill.geometry import squash
    from pybill.orbits import make_orbit
    from pybill.orbits.certify import certify
    from pybill.orbits.certify.geometry import exact_squash
    from pybill.orbits.continuation import continue_in_c
    from pybill.orbits.find import refine
    start = (0.43632, -0.68220)  # a point of the bblrlbrlr orbit of squash(0.1, 8.0)
    o8 = refine(squash(0.1, 8.0), *start, 9)
    assert o8.kind == "elliptic" and sorted(o8.code) == sorted("bblrlbrlr")
    ext = at.continue_island(0.1, 8.0, o8.points, 9, 9.0)
    assert ext["c"] == 8.639 and ext["end_reason"] == "no longer elliptic" and 8.6395 <= ext["end"] < 8.6405
    br = continue_in_c(o8, 0.1, 8.0, 8.639, max_step=0.02, follow_doubling=0)
    o = br.orbits[-1]
    cert = certify(exact_squash("0.1", "8.639"), make_orbit(exact_squash("0.1", "8.639"), *o.points[0], 9))
    assert cert.certified and -2 < o.trace < -1.9
    above = continue_in_c(o, 0.1, 8.639, 8.641, max_step=0.0005, follow_doubling=0).orbits[-1]
    assert above.trace < -2


def test_islands_from_another_store_raise_lo_but_its_no_island_verdicts_do_not(tmp_path):
    """A certified island of another store (other settings or seeds) above
    this store's largest one becomes lo; that store's "no island" rows change
    nothing (no continuation here: the fake rows have no orbit to follow)."""
    fake = FakeStore({0.3: 7.3})
    out = str(tmp_path / "a.sqlite")
    other = FakeStore({0.3: 9.1})
    rows_other, _ = other.scan([(0.3, 8.5), (0.3, 9.0), (0.3, 20.0)], str(tmp_path / "o.sqlite"), mode="new",
                               extend=True)
    other.certify(None, rows_other)
    import pybill.scans.atlas as atm
    orig = atm._certified_elsewhere
    atm._certified_elsewhere = lambda paths, bs: {(0.3, 9.0): dict(
        next(r for r in rows_other if r["c"] == 9.0), _store="o.sqlite", trace=0.5)} if paths else {}
    try:
        br, rows, rounds = at.atlas("0.3", "2:40:2", out, scan_fn=fake.scan, certify_fn=fake.certify,
                                    continuation=False, islands_from=["o.sqlite"])
    finally:
        atm._certified_elsewhere = orig
    (x,) = br
    assert x["lo_by"] == "continuation" and x["lo"] == 9.0 and x["hi"] - x["lo"] <= 0.1
    assert x["continued"]["source"] == "o.sqlite" and x["continued"]["end_reason"] == "certified in another store"


def test_a_missing_islands_from_store_is_refused_before_any_scan(tmp_path, capsys):
    out = tmp_path / "a.sqlite"
    assert main(["scan", "--b", "0.6", "--c", "6", "--adaptive", "--islands-from", str(tmp_path / "none.sqlite"),
                 "--out", str(out), "--quiet"]) == 2
    assert "none.sqlite: no such results store" in capsys.readouterr().err
    assert not out.exists()
