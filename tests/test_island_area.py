"""The island area (pybill.orbits.island_area) and the scan's detection limit
(pybill.scans.detection): physics identities and the committed calibration."""
import json
import os

import numpy as np
import pytest

from pybill.geometry import squash
from pybill.orbits import find_symmetric
from pybill.orbits.island_area import island_area_mc
from pybill.scans.detection import CALIBRATED, detection_limit, limit_sentence
from pybill.scans.islands import PAPER_DETECT, DetectSettings

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _orbits(table, n):
    return [o for o in find_symmetric(table, n)]


@pytest.fixture(scope="module")
def engine():
    from pybill.engine import Engine
    return Engine(device=None, precision="double")


def test_islands_of_one_chain_have_equal_areas(engine):
    """f maps the island around point j onto the one around point j + 1 and
    preserves dk dp: the chain's area measured around either point agrees
    (within 4 standard errors). The period-4 elliptic orbit of (0.4, 7.5)."""
    t = squash(0.4, 7.5)
    orb = next(o for o in _orbits(t, 4) if o.kind == "elliptic")
    a = island_area_mc(t, orb.points, engine, starts=6000, returns=200)
    b = island_area_mc(t, np.roll(orb.points, -1, axis=0), engine, starts=6000, returns=200, seed=1)
    assert a["fraction"] > 1e-4 and b["fraction"] > 1e-4
    assert abs(a["fraction"] - b["fraction"]) < 4 * np.hypot(a["error"], b["error"])


def test_a_hyperbolic_orbit_has_no_island(engine):
    t = squash(0.4, 7.5)
    orb = next(o for o in _orbits(t, 4) if o.kind == "hyperbolic")
    a = island_area_mc(t, orb.points, engine, starts=3000, returns=100, h_min=1e-4)
    assert a["fraction"] == 0.0 and a["regular"] == 0


def test_area_does_not_depend_on_the_first_box(engine):
    """Starting from a box 4x smaller or 4x larger gives the same area:
    the box adapts to the island (0.6, 1.6), period 2, r l."""
    t = squash(0.6, 1.6)
    orb = next(o for o in _orbits(t, 2) if o.kind == "elliptic")
    a = island_area_mc(t, orb.points, engine, starts=6000, returns=100, h0=0.016)
    b = island_area_mc(t, orb.points, engine, starts=6000, returns=100, h0=0.064, seed=2)
    assert 0.03 < a["fraction"] < 0.2
    assert abs(a["fraction"] - b["fraction"]) < 4 * np.hypot(a["error"], b["error"]) + 0.02 * a["fraction"]


def test_bad_points_are_one_line_errors():
    from pybill.errors import UserError
    with pytest.raises(UserError, match="points must be"):
        island_area_mc(squash(0.6, 1.6), [1.0, 2.0])


def test_calibration_is_the_committed_one():
    """The constants pybill states in its verdicts are those of
    figures/detection_limit.json (scripts/detection_limit.py)."""
    with open(os.path.join(ROOT, "figures", "detection_limit.json")) as f:
        data = json.load(f)
    got = {(s["walkers"], s["collisions"]): s for s in data["settings"]}
    d = DetectSettings()
    assert set(got) == {(w, n) for w, n, *_ in CALIBRATED}
    for (w, n, alpha, eps, tau), c in CALIBRATED.items():
        assert (alpha, eps, tau) == (d.alpha, d.eps, d.clone_every)
        assert c["a0"] == pytest.approx(got[(w, n)]["a0"], rel=0.005)
        assert c["a99"] == pytest.approx(got[(w, n)]["a99"], rel=0.005)
        assert c["a99"] == pytest.approx(c["a0"] * np.log(100), rel=0.01)


def test_limit_of_the_defaults_and_of_other_settings():
    assert detection_limit(DetectSettings())["calibrated"]
    assert detection_limit(PAPER_DETECT)["calibrated"]
    other = DetectSettings(walkers=300, collisions=600)
    assert detection_limit(other) == {"a99": None, "a0": None, "calibrated": False}
    assert "not calibrated" in limit_sentence(other)
    assert "99% probability" in limit_sentence(DetectSettings())
    assert not detection_limit(DetectSettings(cells=96))["calibrated"]  # (a setting that changes verdicts)
    assert detection_limit(DetectSettings(digit_N=100))["calibrated"]  # (one that changes only evidence)
