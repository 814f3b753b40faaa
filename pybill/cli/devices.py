"""``pybill devices``: the OpenCL platforms and devices pybill can use."""
from __future__ import annotations

import json


def register(subparsers):
    ap = subparsers.add_parser("devices", help="list OpenCL platforms/devices and their fp64 support",
                               description="List every OpenCL device (all platforms) with its double-precision "
                                           "support. The index or a name substring selects it: "
                                           "Engine(device=...).")
    ap.add_argument("--json", action="store_true", help="machine-readable output")
    ap.set_defaults(func=handler)


def handler(args) -> int:
    from ..cli.main import PybillError
    from ..engine import EngineError, list_devices

    try:
        devs = list_devices()
    except EngineError as e:
        raise PybillError(str(e)) from None
    if args.json:
        print(json.dumps([d.as_dict() for d in devs], indent=2))
        return 0
    default = next((d.index for d in devs if d.fp64), None)
    print(f"{'#':>2}  {'fp64':4}  {'type':6}  {'CUs':>4}  {'mem MiB':>8}  device (platform)")
    for d in devs:
        mark = "*" if d.index == default else " "
        print(f"{d.index:>2}{mark} {'yes' if d.fp64 else 'no':4}  {d.type:6}  {d.compute_units:>4}  "
              f"{d.global_mem_mib:>8}  {d.name} ({d.platform})")
    print("* default device for precision='double' (PYOPENCL_CTX overrides)")
    return 0
