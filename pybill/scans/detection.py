"""The scan's detection limit: the smallest island (as a fraction of the
phase space [0, P) x [-1, 1]) that a scan with given settings finds with
99 % probability.

Calibrated by ``scripts/detection_limit.py`` on 20 tables whose islands
are followed by continuation and measured by Monte Carlo
(:func:`pybill.orbits.island_area.island_area_mc`), 20 seeds each; the
numbers below are those of the committed ``figures/detection_limit.json``
(a test fails when they differ). Model: P(found | A) = 1 - exp(-A / A0),
fitted by maximum likelihood; A99 = A0 ln 100.

The limit is a statement about the calibration tables. Detection depends on
more than the area: above c0(b) the walkers compete with the parabolic
diametrical family, and a high-period island can lose to it
(docs/scans.md, "The detection limit").
"""
from __future__ import annotations

__all__ = ["CALIBRATED", "EVIDENCE_ONLY", "detection_limit", "limit_sentence", "settings_key"]

#: (walkers, collisions, alpha, eps, clone_every) -> fitted A0 and A99 (phase-space fractions)
CALIBRATED = {
    (4000, 500, -1.0, 1e-3, 10): {"a0": 2.81e-4, "a99": 1.29e-3},
    (1000, 2000, -1.0, 1e-3, 10): {"a0": 4.14e-4, "a99": 1.91e-3},
    (4000, 1000, -1.0, 1e-3, 10): {"a0": 3.25e-4, "a99": 1.50e-3},
    (8000, 500, -1.0, 1e-3, 10): {"a0": 2.88e-4, "a99": 1.33e-3},
}


#: settings that change only the evidence (the digits, the area estimate), never the verdict
EVIDENCE_ONLY = ("digit_walkers", "digit_N", "area_orbits", "area_rmax", "area_N")


def settings_key(settings) -> tuple:
    """The calibration key of a DetectSettings."""
    return (int(settings.walkers), int(settings.collisions), float(settings.alpha), float(settings.eps),
            int(settings.clone_every))


def detection_limit(settings) -> dict:
    """{"a99": fraction or None, "a0": ..., "calibrated": bool} for a
    DetectSettings: calibrated when its walkers, collisions, alpha, eps and
    clone_every are a calibrated combination and every other setting that
    can change a verdict (clustering, candidates, Newton) is the default."""
    from dataclasses import asdict, replace

    from .islands import DetectSettings
    d = asdict(settings)
    base = asdict(replace(DetectSettings(), walkers=settings.walkers, collisions=settings.collisions,
                          alpha=settings.alpha, eps=settings.eps, clone_every=settings.clone_every))
    same = all(d[k] == base[k] for k in d if k not in EVIDENCE_ONLY)
    c = CALIBRATED.get(settings_key(settings)) if same else None
    if c is None:
        return {"a99": None, "a0": None, "calibrated": False}
    return {"a99": c["a99"], "a0": c["a0"], "calibrated": True}


def limit_sentence(settings) -> str:
    """The clause a 'no island found' verdict ends with."""
    lim = detection_limit(settings)
    if not lim["calibrated"]:
        return "detection limit not calibrated for these settings"
    return (f"an island of area >= {lim['a99']:.2g} of the phase space is found with 99% probability "
            "at these settings")
