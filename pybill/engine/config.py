"""The one kernel configuration: every build switch of pybill's kernels as a
field of a frozen dataclass, rendered as ``-D`` options, and the key of the
program cache (``pybill.engine.programs.get_program``).

``kernels/pyb_config.h`` (included first by walkers.cl and lwd.cl) stops a
build with ``#error`` for every switch that is not set, so a build that
forgets one fails instead of compiling something else. ``SWITCHES`` maps
each field to its macro; adding a switch is one field here (with its
default) and one line in pyb_config.h (tests/test_engine_config.py checks
that the two agree).

``Engine.config(**fields)`` gives the engine's configuration (width,
precision, sub-group branches, the piece layout, its expert ``options``)
with the given fields; ``KernelConfig.replace(**fields)`` a variant (the
fused gather, the copy kernel, LWD's sizes in
``extra``).
"""
from __future__ import annotations

import dataclasses

__all__ = ["SWITCHES", "KernelConfig"]

#: field -> macro of every switch (each always set, 0/1 or a number, except
#: PYB_SINGLE, which is defined or not)
SWITCHES = {"width": "PYB_W", "single": "PYB_SINGLE", "sgany": "PYB_SGANY", "fullscan": "PYB_FULLSCAN",
            "tangent": "PYB_TANGENT", "noise": "PYB_NOISE", "history": "PYB_HISTORY", "gather": "PYB_GATHER",
            "flights": "PYB_FLIGHTS", "testmap": "PYB_TESTMAP", "maxp": "PYB_MAXP", "general": "PYB_GENERAL",
            "npc": "PYB_NPC", "multi": "PYB_MULTI", "uniform": "PYB_UNIFORM", "holes": "PYB_HOLES"}
_FIELD = {m: f for f, m in SWITCHES.items()}


@dataclasses.dataclass(frozen=True)
class KernelConfig:
    """Every build switch of one program (see the module doc).

    width: walkers per work item (PYB_W, 1 or the engine's vector width);
    single: float32 build (PYB_SINGLE); sgany: sub_group_any branches
    (PYB_SGANY); fullscan: every piece tested each step (PYB_FULLSCAN);
    tangent, noise, history, gather, flights: the advance's parts
    (walkers.cl); testmap: 0 billiards, 1 cat, 2 baker; maxp, general, npc,
    multi, uniform: the table layout (pyb_geometry.h); holes: the hole
    segments of an open billiard (PYB_HOLES, 0: closed; walkers.cl). layout: the piece
    record's offsets and tolerances ((name, value) pairs,
    ``pybill.engine.systems.layout_defines``); extra: any other defines
    ((name, value) pairs: LWD's sizes, an engine's expert options)."""

    width: int = 1
    single: bool = False
    sgany: int = 0
    fullscan: int = 0
    tangent: int = 0
    noise: int = 0
    history: int = 0
    gather: int = 0
    flights: int = 0
    testmap: int = 0
    maxp: int = 1
    general: int = 0
    npc: int = 0
    multi: int = 0
    uniform: int = 1
    holes: int = 0
    layout: tuple = ()
    extra: tuple = ()

    def replace(self, **fields) -> KernelConfig:
        """This configuration with ``fields`` changed (a switch's field
        name, or its macro: ``PYB_GATHER=1``; other macros go to extra)."""
        own = {}
        extra = dict(self.extra)
        for k, v in fields.items():
            if k in SWITCHES or k in ("layout", "extra"):
                own[k] = v
            elif k in _FIELD:
                own[_FIELD[k]] = v
            else:
                extra[k] = v
        if "extra" not in own:
            own["extra"] = tuple(sorted(extra.items()))
        return dataclasses.replace(self, **{k: _norm(k, v) for k, v in own.items()})

    def defines(self) -> dict:
        """Every macro of this configuration: name -> value (True: a bare
        ``-D NAME``); PYB_SINGLE only in a float32 build."""
        d = dict(self.layout)
        for f, m in SWITCHES.items():
            v = getattr(self, f)
            if f == "single":
                if v:
                    d[m] = True
                continue
            d[m] = int(v)
        d.update(self.extra)
        return d


def _norm(key, v):
    if key in ("layout", "extra"):
        return tuple(sorted(dict(v).items()))
    if key == "single":
        return bool(v)
    return int(v)
