"""Periodic orbits: closed forms, paper values, Newton, continuation events."""
import json
import math

import numpy as np
import pytest

from pybill.cli.main import main
from pybill.dynamics import billiard_map
from pybill.geometry import c0, squash
from pybill.orbits import (certify, classify, continue_in_c, find_symmetric, make_orbit, newton, orbit_data,
                           orbits_from_points, refine, same_code)
from pybill.orbits.certify.geometry import exact_squash
from paper_geometry import paper_squash, period2_trace


def rl_trace_closed_form(c):
    """b = 1: s = (2 - 2 w/R_inf)^2 - 2 with w = 1 + sqrt(1+c^2) - c, R_inf = sqrt(1+c^2)/2."""
    S = math.hypot(1.0, c)
    q = 2.0 * (1.0 + S - c) / S
    return (2.0 - 2.0 * q) ** 2 - 2.0


def rl_orbit(b, c):
    orbs = [o for o in find_symmetric(squash(b, c), 2, n_scan=300) if o.code == "lr"]
    assert len(orbs) == 1
    return orbs[0]


@pytest.mark.parametrize("c", [1.05, 1.5, 3.0, 5.0, 20.0, 1e3, 1e6])
def test_b1_period2_trace_closed_form_and_elliptic(c):
    o = rl_orbit(1.0, c)
    t = squash(1.0, c)
    assert o.trace == pytest.approx(rl_trace_closed_form(c), abs=1e-9)
    # midpoints of the side arcs, perpendicular bounces
    ks = sorted(o.points[:, 0])
    assert ks == pytest.approx(sorted(t.k_mid[[1, 3]]), abs=1e-10)
    assert np.abs(o.points[:, 1]).max() < 1e-12
    assert o.kind == "elliptic"


def test_b1_period2_touches_minus_two_at_isolated_c():
    # s = -2 exactly where w = R_inf: 3c^2 - 8c + 3 = 0, c* = (4 + sqrt 7)/3
    cs = (4 + math.sqrt(7)) / 3
    assert rl_trace_closed_form(cs) == pytest.approx(-2.0, abs=1e-14)
    o = rl_orbit(1.0, cs)
    assert o.trace == pytest.approx(-2.0, abs=1e-10)
    assert o.kind == "parabolic"  # the classifier's tolerance band |s| - 2 <= 1e-9
    for c in (cs - 1e-3, cs + 1e-3):
        assert rl_orbit(1.0, c).kind == "elliptic"
    # the circle limit: diameter, s = +2
    assert classify(rl_trace_closed_form(1.0)) == "parabolic"


@pytest.mark.parametrize("b, c", [(0.6, 1.6), (0.2, 2.0), (0.05, 1.2), (0.8, 9.0), (0.3, 1.01), (0.95, 30.0)])
def test_period2_trace_is_the_resonator_formula(b, c):
    """The r l orbit of any squash table with c < c0(b): its trace is the optical
    resonator's s = 4 g1 g2 - 2 with g = 1 - L/R_inf, L its length, for the table
    built as the paper's Appendix builds it (tests/paper_geometry.py), and its
    length is that table's 2 R_inf - (distance of the side arcs' centres)."""
    s, L = period2_trace(b, c)
    t = squash(b, c)
    o = refine(t, t.k_mid[3], 0.0, 2)
    assert o.code == "lr" and o.trace == pytest.approx(s, abs=1e-12)
    pts = t.point(o.points[:, 0])
    assert np.linalg.norm(pts[0] - pts[1]) == pytest.approx(L, abs=1e-12)
    assert o.kind == classify(s) and paper_squash(b, c).perimeter == pytest.approx(t.perimeter, rel=1e-13)


@pytest.mark.parametrize("b", [0.2, 0.5, 0.8])
def test_period2_rl_geometric_destruction_at_c0(b):
    o = rl_orbit(b, 1.5)
    br = continue_in_c(o, b, 1.5, c0(b) + 0.5, max_step=0.25)
    ev = [e for e in br.events if e.type == "geometric-destruction"]
    assert len(ev) == 1 and ev[0].value == pytest.approx(c0(b), abs=1e-6)
    assert br.values[-1] < c0(b) and all(x.kind == "elliptic" for x in br.orbits)
    # beyond c0 no r l orbit at all
    assert not [x for x in find_symmetric(squash(b, c0(b) + 0.05), 2, n_scan=300) if x.code == "lr"]


@pytest.fixture(scope="module")
def p4():
    t = squash(0.4, 8.59)
    orbs = [o for o in find_symmetric(t, 4, n_scan=800) if same_code(o.code, "brlr")]
    assert len(orbs) == 1
    return orbs[0]


def test_period4_found_and_coded(p4):
    assert p4.code == "brlr" and same_code(p4.code, "rbrl")
    assert p4.kind == "elliptic" and -2 < p4.trace < -1.9
    # perpendicular bounces on the bottom and the left arc (figure f:orbits(a))
    t = squash(0.4, 8.59)
    perp = [t.label_of(np.array([k]))[0] for k, p in p4.points if abs(p) < 1e-12]
    assert sorted(perp) == ["b", "l"]


def _brlr(c):
    """The b r l r orbits of squash(0.4, c) from a dense symmetric-line search."""
    t = exact_squash("0.4", c)
    return t, [o for o in find_symmetric(t, 4, n_scan=4000) if same_code(o.code, "brlr")]


#: brackets of the two bifurcations of the b r l r orbit at b = 0.4, each side
#: decided by certificates (ball arithmetic): at 6.7288 an elliptic orbit
#: (s < 2 certified) and a hyperbolic one (s > 2 certified) exist, at 6.7268
#: neither does -- a saddle-node (fold) between; at 8.6006 the orbit is
#: certified elliptic (s > -2), at 8.6008 certified hyperbolic (s < -2) -- a
#: period doubling between
SN_BRACKET = ("6.7268", "6.7288")
PD_BRACKET = ("8.6006", "8.6008")


def test_the_bifurcation_brackets_are_certified():
    t, below = _brlr(SN_BRACKET[0])
    assert not below
    t, above = _brlr(SN_BRACKET[1])
    certs = sorted((certify(t, o) for o in above), key=lambda x: x.trace[0])
    assert len(certs) == 2
    assert certs[0].certified and certs[0].trace[1] < 2  # elliptic, s < 2
    assert certs[1].failed == "hyperbolic" and certs[1].trace[0] > 2  # the partner, s > 2
    for c, elliptic in zip(PD_BRACKET, (True, False)):
        t, (o,) = _brlr(c)
        cert = certify(t, o)
        if elliptic:
            assert cert.certified and cert.trace[0] > -2
        else:
            assert cert.failed == "hyperbolic" and cert.trace[1] < -2


@pytest.mark.slow
def test_period4_window_and_period_doubling(p4):
    down = continue_in_c(p4, 0.4, 8.59, 6.0)
    up = continue_in_c(p4, 0.4, 8.59, 8.7)
    sn = [e for e in down.events if e.type == "saddle-node"]
    pd = [e for e in up.events if e.type == "period-doubling"]
    assert len(sn) == 1 and len(pd) == 1
    # s -> +2 (fold) at the lower end, s = -2 at the upper end: inside the certified brackets
    assert float(SN_BRACKET[0]) < sn[0].value < float(SN_BRACKET[1])
    assert float(PD_BRACKET[0]) < pd[0].value < float(PD_BRACKET[1])
    s = np.concatenate([down.traces, up.traces])
    assert s.max() == pytest.approx(2, abs=2e-3) and s.min() < -2
    # the elliptic period-8 orbit just after the doubling
    child = pd[0].child
    assert child is not None and child.orbits[0].code == "brlrbrlr"
    near = [o for v, o in zip(child.values, child.orbits) if 8.602 <= v <= 8.65]
    assert near and all(o.kind == "elliptic" for o in near)
    assert all(o.kind == "hyperbolic" for v, o in zip(up.values, up.orbits) if v > 8.602)


def test_newton_quadratic_and_return(p4):
    t = squash(0.4, 8.59)
    k0, pp0 = p4.points[1]
    r = newton(t, [k0 + 2e-3], [pp0 - 1e-3], 4, tol=1e-15, max_iter=12)
    h = r.history[:, 0]
    h = h[np.isfinite(h)]
    # e_{i+1} <= C e_i^2 in the asymptotic regime
    pairs = [(a, b) for a, b in zip(h[:-1], h[1:]) if 1e-12 < b and a < 1e-2]
    assert len(pairs) >= 2
    for a, b in pairs:
        assert math.log(b) / math.log(a) > 1.7, (a, b)
    assert r.residual[0] < 1e-13
    o = make_orbit(t, r.k[0], r.p[0], 4)
    # the refined orbit returns to itself
    k, p = o.points[0]
    for _ in range(4):
        st = billiard_map(t, k, p)
        k, p = st.k[0], st.p[0]
    assert abs((k - o.points[0, 0] + 1) % t.perimeter - 1) < 1e-11 and abs(p - o.points[0, 1]) < 1e-11


def test_trace_relation_odd_and_even_periods():
    t = squash(0.4, 3.0)
    for n in (3, 4, 5):
        orbs = find_symmetric(t, n, n_scan=600)
        assert orbs
        for o in orbs[:4]:
            d = orbit_data(t, [o.points[0, 0]], [o.points[0, 1]], n)
            bt = np.trace(d["J"][0])
            assert bt == pytest.approx((-1) ** n * o.trace, rel=1e-7, abs=1e-7)
            assert o.birkhoff_trace == pytest.approx(bt, rel=1e-7, abs=1e-7)
            if o.kind == "hyperbolic":
                assert o.lyapunov == pytest.approx(math.acosh(abs(o.trace) / 2) / n, rel=1e-9)


def test_mirror_symmetry_and_points_to_orbits(p4):
    t = squash(0.4, 8.59)
    # R(k, p) = (-k, -p) maps the orbit b r l r onto b l r l with the same trace
    kk, pp = np.mod(-p4.points[:, 0], t.perimeter), -p4.points[:, 1]
    m = make_orbit(t, kk[0], pp[0], 4)
    assert m.code == "blrl" and m.residual < 1e-11
    assert m.trace == pytest.approx(p4.trace, abs=1e-10)
    # walkers scattered around both orbits -> exactly these two distinct orbits
    rng = np.random.default_rng(1)
    ks = np.concatenate([p4.points[:, 0], kk]) + 1e-3 * rng.standard_normal(8)
    ps = np.concatenate([p4.points[:, 1], pp]) + 1e-3 * rng.standard_normal(8)
    found = orbits_from_points(t, ks, ps, [4])
    assert sorted(o.code for o in found) == ["blrl", "brlr"]
    # refine takes k modulo the perimeter
    o = refine(t, p4.points[0, 0] + 3 * t.perimeter, p4.points[0, 1], 4)
    assert o.code == "brlr" and abs(o.trace - p4.trace) < 1e-10


def test_cli_find_and_continue_json(capsys):
    assert main(["orbits", "find", "0.4", "8.59", "--period", "4", "--near", "3.985", "0", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["period"] == 4 and d["code"] == "brlr" and d["kind"] == "elliptic"
    cert = certify(exact_squash("0.4", "8.59"), refine(squash(0.4, 8.59), 3.985, 0.0, 4))
    assert len(d["points"]) == 4 and cert.trace[0] <= d["trace"] <= cert.trace[1]  # the certified enclosure
    assert cert.trace[1] - cert.trace[0] < 1e-10
    assert main(["orbits", "continue", "0.4", "8.59", "--period", "4", "--near", "3.985", "0",
                 "--c-to", "8.62", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert {"c", "trace", "kind", "points"} <= set(d["branch"][0])
    pd = [e for e in d["events"] if e["type"] == "period-doubling"]
    assert len(pd) == 1 and float(PD_BRACKET[0]) < pd[0]["c"] < float(PD_BRACKET[1])
    assert main(["orbits", "find", "0.4", "8.59", "--period", "0"]) == 2
    assert main(["orbits", "find", "0.4", "0.5", "--period", "2"]) == 2
    err = capsys.readouterr().err
    assert "c=0.5" in err or "0.5" in err


# ------------------------------------------------ families of periodic orbits
def test_a_family_of_periodic_orbits_is_detected_and_has_no_events():
    """The period-2 orbit 'bb' of squash(0.4, 8.59) near k = 0.3 is a diameter of the bottom arc's
    circle: turned along the arc it stays a period-2 orbit (a family, s = 2 everywhere). Its trace
    wobbles around 2 by rounding only: no saddle-node may be reported, for any step size."""
    from pybill.orbits import refine
    from pybill.orbits.continuation import on_family
    t = squash(0.4, 8.59)
    o = refine(t, 0.3, 0.0, 2)
    assert o.code == "bb" and on_family(t, o)
    # the family itself: the diameter turned along the arc (its first point moved by 0.01 into the arc,
    # away from the joint it sits next to) is again a period-2 orbit, without Newton
    moved = orbit_data(t, [o.points[0, 0] - 0.01, o.points[0, 0] + 0.01], [0.0, 0.0], 2)
    assert min(abs(moved["K"][-1] - moved["K"][0])) < 1e-12
    for step, max_step in ((0.01, 0.05), (0.003, 0.02), (0.02, 0.1)):
        br = continue_in_c(o, 0.4, 8.59, 9.0, step=step, max_step=max_step)
        assert br.stop_reason == "reached end" and br.on_family and all(br.family)
        assert br.events == [], [(e.type, e.value) for e in br.events]


def test_isolated_orbits_are_not_a_family_and_their_events_do_not_move_with_the_step(p4):
    """The period-doubling of the period-4 orbit (trace through -2) is found at the same c, to the
    bisection tolerance, whatever the step; a sign change of s + 2 brackets it."""
    from pybill.orbits.continuation import on_family
    t = squash(0.4, 8.59)
    assert not on_family(t, p4)
    values = []
    for step, max_step in ((0.01, 0.05), (0.003, 0.02)):
        br = continue_in_c(p4, 0.4, 8.59, 8.7, step=step, max_step=max_step, follow_doubling=0)
        assert not br.on_family
        values.append([(e.type, e.value) for e in br.events])
    assert [v[0] for v in values[0]] == [v[0] for v in values[1]] == ["period-doubling"]
    assert abs(values[0][0][1] - values[1][0][1]) < 1e-8
    c_pd = values[0][0][1]
    from pybill.orbits import refine
    k, p = br.events[0].orbit.points[0]
    s = [refine(squash(0.4, c), k, p, 4).trace for c in (c_pd - 1e-6, c_pd + 1e-6)]
    assert s[0] > -2 > s[1]


def test_cli_says_when_the_branch_is_a_family(capsys):
    assert main(["orbits", "continue", "0.4", "8.59", "--period", "2", "--near", "0.3", "0", "--c-to", "9"]) == 0
    out = capsys.readouterr().out
    assert "lie on a family of periodic orbits" in out and "event" not in out
    assert main(["orbits", "continue", "0.4", "8.59", "--period", "2", "--near", "0.3", "0", "--c-to", "9",
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["on_family"] and d["events"] == [] and all(x["family"] for x in d["branch"])


def test_newton_stops_a_point_whose_jacobian_lapack_finds_singular():
    """det = 1.1e-13 != 0 in rounding, but LAPACK's pivot is exactly 0 (found
    in a scan at 4000 walkers x 500 collisions): that point stops, unconverged;
    the other converges, and nothing raises."""
    from pybill.orbits.newton import newton_iterate
    bad = np.array([[21.0, 24.0], [36.0, 24.0 * 36.0 / 21.0]])
    assert bad[0, 0] * bad[1, 1] - bad[0, 1] * bad[1, 0] != 0
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.solve(bad, np.ones(2))

    def residual(idx, k, p):  # point 0: a linear map with the singular matrix; point 1: F = x - 0.25
        F = np.stack([k - 0.25, p - 0.25], axis=1)
        A = np.repeat(np.eye(2)[None], idx.size, axis=0)
        A[idx == 0] = bad
        return F, A

    r = newton_iterate(residual, np.array([0.5, 0.5]), np.array([0.5, 0.5]), 1.0, 1e-13, 5)
    assert not r.converged[0] and r.converged[1]
    assert r.k[1] == 0.25 and r.p[1] == 0.25
