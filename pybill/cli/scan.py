"""``pybill scan``: island search over a (b, c) grid of squash tables.

    pybill scan --b 0.05:1:0.05 --c 1.2:50:0.2 --seed 1 --out scan.sqlite
    pybill scan ... --resume            # continue a killed scan
    pybill scan ... --resume --extend   # add more tables to the same store
    pybill scan ... --json              # list of {b, c, island, period, code, trace}
    pybill scan ... --plot params.png   # the parameter-space figure
    pybill scan ... --certify           # prove each island (ball arithmetic)
    pybill scan ... --scheduler tcp://host:8786   # on a Dask cluster
    pybill scan --b 0.05:0.95:0.05 --c 1.5:49.5:0.5 --adaptive --atlas atlas.json --plot atlas.png
                                        # c-hat(b) bracketed to +-0.05 (0.5 % above c = 10)
"""
from __future__ import annotations

import json
import os
import sys

from ..errors import UserError
from ..util.checks import MAX_TIMEOUT
from .common import (
    add_engine_args,
    add_limit_args,
    check_alpha,
    check_eps,
    check_memory,
    check_opencl_environment,
    check_output,
    check_picture_path,
    check_work,
    device_from_args,
    finite,
    hidden,
    hold_outputs,
    integer,
)

#: longest period the island analysis may try (the paper's scan uses 20)
MAX_PERIOD = 1000
#: local processes per CPU core at most
WORKERS_PER_CORE = 4

#: bytes per walker of a batch on the device and in the analysis
BYTES_PER_WALKER = 1024


def register(sub):
    from ..scans.grid import MAX_TABLES
    from ..scans.islands import DetectSettings
    d = DetectSettings()
    p = sub.add_parser("scan", help="search (b, c) parameter space for elliptic islands (LWD, alpha < 0)",
                       description=__doc__.split("\n\n")[0].replace("``", ""))
    p.add_argument("--b", required=True, help="b values: start:stop:step (stop included when on the grid), "
                   "a value, or a comma list; each in (0, 1]")
    p.add_argument("--c", required=True, help="c values, same syntax; each >= 1 ('inf' allowed)")
    p.add_argument("--seed", type=integer(0), default=1, help="seed of the whole scan (default 1)")
    p.add_argument("--out", "-o", default="scan.sqlite", help="SQLite results store (default scan.sqlite)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true", help="continue the scan in --out, skipping finished tables")
    g.add_argument("--overwrite", action="store_true", help="discard the results already in --out")
    p.add_argument("--allow-other-device", action="store_true",
                   help="with --resume: add to a store computed on another kind of device or driver (each row "
                        "records its device)")
    p.add_argument("--extend", action="store_true",
                   help="with --resume: add tables outside the store's grid to it (else refused)")
    p.add_argument("--json", action="store_true", help="print the verdicts as a JSON list")
    p.add_argument("--plot", metavar="FILE", help="write the parameter-space figure to FILE")
    p.add_argument("--scheduler", metavar="ADDR", help="Dask scheduler address (tcp://host:port)")
    p.add_argument("--connect-timeout", type=finite, default=10.0, metavar="S",
                   help=f"seconds to wait for the Dask scheduler before giving up (default 10, at most "
                        f"{MAX_TIMEOUT:g})")
    p.add_argument("--worker-timeout", type=finite, default=60.0, metavar="S",
                   help=f"seconds a Dask scan waits with no worker left before it fails (default 60, at most "
                        f"{MAX_TIMEOUT:g}; the finished tables stay stored)")
    p.add_argument("--walkers", type=integer(2), default=d.walkers, help=f"LWD walkers per table (default {d.walkers})")
    p.add_argument("--collisions", type=integer(1), default=d.collisions,
                   help=f"LWD collisions per table, a multiple of {d.clone_every} (default {d.collisions})")
    p.add_argument("--alpha", type=finite, default=d.alpha, help=f"LWD alpha < 0 (default {d.alpha})")
    p.add_argument("--eps", type=finite, default=d.eps, help=f"LWD noise amplitude >= 0 (default {d.eps})")
    p.add_argument("--max-period", type=integer(1, MAX_PERIOD), default=d.max_period,
                   help=f"longest period tried, <= {MAX_PERIOD} (default {d.max_period})")
    p.add_argument("--batch", type=integer(1), default=32,
                   help="tables per device launch (default 32: the paper-size scan of BENCHMARKS.md "
                        "was measured with it, faster than 16; results do not depend on it, every table "
                        "is keyed alone)")
    p.add_argument("--backend", choices=("auto", "numpy", "opencl"), default="auto",
                   help="LWD population: the OpenCL engine (opencl; auto = opencl, an error when no "
                        "engine is available), or the numpy reference population, chosen explicitly "
                        "(default auto)")
    p.add_argument("--workers", type=integer(1), default=1,
                   help=f"local processes (numpy backend; default 1; at most {WORKERS_PER_CORE} per CPU core)")
    p.add_argument("--max-tables", type=integer(1), default=MAX_TABLES,
                   help=f"largest grid accepted, in tables (default {MAX_TABLES})")
    p.add_argument("--certify", action="store_true",
                   help="certify every island verdict's orbit (pybill certify) and store the certificate "
                        "with the evidence")
    p.add_argument("--adaptive", action="store_true",
                   help="the adaptive atlas: after the grid, bisect in c at each b between the largest c with a "
                        "certified island and the next scanned c, until c-hat(b) is bracketed to +-0.05 "
                        "(+-0.5 %% above c = 10); implies --certify; --plot draws the brackets on a log-c axis")
    p.add_argument("--atlas", metavar="FILE.json", default=None,
                   help="with --adaptive: write the brackets, the island verdicts above them and the uncertified "
                        "ones to FILE.json (atomically)")
    p.add_argument("--islands-from", metavar="STORE", action="append", default=[],
                   help="with --adaptive: also follow the certified islands of this results store (a scan with "
                        "other settings or seeds); repeatable")
    p.add_argument("--max-rounds", type=integer(0, 100), default=20,
                   help="with --adaptive: bisection rounds at most (default 20)")
    add_engine_args(p)
    add_limit_args(p, work=True)
    p.add_argument("--quiet", action="store_true", help="no progress bar and no timing line")
    hidden(p, "--no-progress", dest="quiet", action="store_true")
    p.set_defaults(func=cmd_scan)


def _g(x):
    """A number for the text summary ('inf' stays 'inf')."""
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    return f"{x:g}"


def _validate(args):
    """Every check that can be made before the store is created; returns (pairs, detect)."""
    from ..scans.grid import grid, grid_size
    from ..scans.islands import DetectSettings
    if args.alpha >= 0:
        raise UserError(f"island detection needs alpha < 0, got --alpha {args.alpha}")
    check_alpha(args.alpha)
    check_eps(args.eps)
    cores = os.cpu_count() or 1
    if args.workers > WORKERS_PER_CORE * cores:
        raise UserError(f"--workers {args.workers} is more than {WORKERS_PER_CORE} per CPU core "
                        f"({cores} cores here)")
    for opt, v in (("--connect-timeout", args.connect_timeout), ("--worker-timeout", args.worker_timeout)):
        if not 0 < v <= MAX_TIMEOUT:
            raise UserError(f"{opt} must be in (0, {MAX_TIMEOUT:g}] seconds, got {v:g}")
    if args.extend and not args.resume:
        raise UserError("--extend goes with --resume (it adds tables to an existing store)")
    if args.scheduler is not None:
        from ..scans.runner import check_scheduler_address
        check_scheduler_address(args.scheduler)
    try:
        grid_size(args.b, args.c, max_tables=args.max_tables)  # (the caps, before anything is built)
        pairs = grid(args.b, args.c, max_tables=args.max_tables)
        detect = DetectSettings(walkers=args.walkers, collisions=args.collisions, alpha=args.alpha,
                                eps=args.eps, max_period=args.max_period)
    except ValueError as e:
        raise UserError(str(e)) from None
    if detect.collisions % detect.clone_every:
        raise UserError(f"--collisions {args.collisions} must be a multiple of {detect.clone_every} "
                        "(collisions between resamplings)")
    check_output(args.out, "--out", in_place=True)
    check_picture_path(args.plot, "--plot")
    if args.backend != "numpy" and args.scheduler is None:
        check_opencl_environment(args)
    batch = min(args.batch, len(pairs))
    check_memory(float(batch) * args.walkers * BYTES_PER_WALKER,
                 f"--batch {batch} x --walkers {args.walkers}", args)
    check_work(float(len(pairs)) * args.walkers * args.collisions,
               f"{len(pairs)} tables x --walkers {args.walkers} x --collisions {args.collisions}", args)
    return pairs, detect


def _run_options(args, dev) -> dict:
    """The options of pybill.scans.runner.scan that the command line gives
    the same way to a scan and to an adaptive atlas."""
    return {"batch": args.batch, "backend": args.backend, "scheduler": args.scheduler, "workers": args.workers,
            "devices": None if dev is None else [dev], "connect_timeout": args.connect_timeout,
            "worker_timeout": args.worker_timeout, "precision": args.precision,
            "allow_other_device": args.allow_other_device, "option": "--out"}


def cmd_scan(args):
    from ..scans.figure import plot_parameter_space
    from ..scans.runner import scan
    from ..scans.summary import c_hat, verdict_list

    pairs, detect = _validate(args)
    mode = "resume" if args.resume else ("overwrite" if args.overwrite else "new")
    if args.adaptive:
        return _adaptive(args, detect, mode)
    for opt, v in (("--atlas", args.atlas), ("--max-rounds", args.max_rounds != 20),
                   ("--islands-from", args.islands_from)):
        if v:
            raise UserError(f"{opt} goes with --adaptive")
    wanted = set(pairs)
    dev = device_from_args(args)
    with hold_outputs(("--out", args.out), ("--plot", args.plot)):  # (for the whole command)
        rows, timing = scan(pairs, args.out, seed=args.seed, detect=detect, mode=mode,
                            progress=False if args.quiet else None, extend=args.extend, **_run_options(args, dev))
        rows = [r for r in rows if (r["b"], r["c"]) in wanted]
        if args.certify:
            from ..scans.islands import certify_stored
            certify_stored(args.out, rows, progress=False if args.quiet else None)
        if args.plot:
            plot_parameter_space(rows, args.plot, option="--plot")
    certs = {(r["b"], r["c"]): r["evidence"].get("certificate") for r in rows}
    verdicts = verdict_list(rows)
    for v in verdicts:
        ct = certs.get((v["b"], v["c"]))
        if ct is not None:
            v["certified"] = bool(ct["certified"])
            if not ct["certified"]:  # (why not: the failed condition, and the certificate's sentence)
                v["not_certified"] = {"failed": ct.get("failed", ""), "reason": ct.get("reason", "")}
    if args.json:
        print(json.dumps(verdicts, indent=1))
        return 0
    for v in verdicts:
        what = (f"island  period {v['period']:>2}  {v['code']:<20s} trace {v['trace']:+.6f}" if v["island"]
                else "no island found")
        if "certified" in v:
            what += "  certified" if v["certified"] else "  not certified: " + certs[(v["b"], v["c"])]["failed"]
        print(f"b={_g(v['b']):<6s} c={_g(v['c']):<8s} {what}")
    print("c-hat(b) (no island found above):", file=sys.stdout)
    for d in c_hat(rows):
        lo = "-" if d["lower"] is None else _g(d["lower"])
        up = ">max" if d["upper"] is None else _g(d["upper"])
        print(f"  b={_g(d['b']):<6s} c-hat in ({lo}, {up}]")
    if not args.quiet:
        print(f"{len(rows)} tables in {args.out}; wall {timing['wall']:.1f}s", file=sys.stderr)
    return 0


def _adaptive(args, detect, mode) -> int:
    """``pybill scan --adaptive`` (pybill.scans.atlas): the grid, then bisection near c-hat(b)."""
    from ..scans.atlas import atlas, atlas_json, plot_atlas
    from ..util.atomic import save_figure, write_bytes
    if args.atlas is not None:
        if not args.atlas.endswith(".json"):
            raise UserError(f"--atlas must end in .json, got {args.atlas!r}")
        check_output(args.atlas, "--atlas", in_place=True)
    dev = device_from_args(args)
    with hold_outputs(("--out", args.out), ("--plot", args.plot), ("--atlas", args.atlas)):
        br, rows, rounds = atlas(args.b, args.c, args.out, seed=args.seed, detect=detect, mode=mode,
                                 max_rounds=args.max_rounds, progress=False if args.quiet else None,
                                 islands_from=args.islands_from, **_run_options(args, dev))
        import pybill
        command = (f"pybill scan --b {args.b} --c {args.c} --seed {args.seed} --walkers {detect.walkers} "
                   f"--collisions {detect.collisions} --alpha {detect.alpha:g} --eps {detect.eps:g} "
                   f"--max-period {detect.max_period} --adaptive --max-rounds {args.max_rounds} --out {args.out}"
                   + "".join(f" --islands-from {p}" for p in args.islands_from)
                   + (" --resume" if args.resume else ""))
        doc = atlas_json(br, stamp={"pybill": pybill.__version__, "command": command, "seed": args.seed,
                                    "settings": detect.to_dict(), "grid": {"b": args.b, "c": args.c},
                                    "tables": len(rows), "rounds": rounds})
        if args.atlas is not None:
            write_bytes(args.atlas, (json.dumps(doc, indent=1) + "\n").encode(), option="--atlas")
        if args.plot:
            save_figure(plot_atlas(br), args.plot, dpi=150, option="--plot")
    if args.json:
        print(json.dumps(doc, indent=1))
        return 0
    for x in br:
        if x["lo"] is None:
            where = f"no certified island (c-hat < {_g(x['hi'])})"
        elif x["hi"] is None:
            where = f"c-hat >= {_g(x['lo'])} (island at the largest c scanned)"
        else:
            where = f"c-hat in ({_g(x['lo'])}, {_g(x['hi'])}]" + ("" if x["done"] else "  (not refined: --max-rounds)")
        if x.get("lo_by") == "continuation":
            e = x["continued"]
            src = f" of {e['source']}" if e.get("source") else ""
            where += (f"  (lo: the period-{e['period']} island{src} at c = {_g(e['from'])}"
                      + (f", followed by continuation, certified; elliptic up to c = {e['end']:.4f})"
                         if e["c"] > e["from"] else ", certified)"))
        extra = ("; island verdicts above, not certified: "
                 + ", ".join(f"c={_g(r['c'])} ({r['reason']})" for r in x["reappear"])) if x["reappear"] else ""
        print(f"b={_g(x['b']):<6s} {where}{extra}")
    if not args.quiet:
        print(f"{len(rows)} tables in {args.out} after {rounds} bisection rounds", file=sys.stderr)
    return 0
