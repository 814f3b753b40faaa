"""Intel's CPU OpenCL runtime as an optional fast device.

``pip install intel-opencl-rt intel-cmplr-lib-rt`` (or ``pip install
pybill[intel]``) puts ``libintelocl.so`` in ``<prefix>/lib``, but the ICD file
it ships (``<prefix>/etc/OpenCL/vendors/intel-cpu.icd``) names a placeholder
path (/opt/anaconda1anaconda2anaconda3/lib/libintelocl.so), so the OpenCL
loader never finds it. pybill points the loader at the real library through
``OCL_ICD_FILENAMES``, which must be set before the first OpenCL call:

* automatically when ``PYBILL_INTEL=1`` is in the environment (pybill.engine
  calls :func:`enable` on import), or
* by exporting what ``python -m pybill.engine.intel_setup`` prints
  (it also checks, in a subprocess, that the Intel device then appears).

Nothing in pybill requires it; tests never enable it.
"""
from __future__ import annotations

import glob
import os
import subprocess
import sys

ENV_FLAG = "PYBILL_INTEL"


def find_library() -> str | None:
    """Absolute path of libintelocl.so (env PYBILL_INTEL_LIB, else sys.prefix/lib), or None."""
    cand = os.environ.get("PYBILL_INTEL_LIB")
    if cand and os.path.exists(cand):
        return os.path.abspath(cand)
    for base in {sys.prefix, sys.base_prefix, os.path.dirname(os.path.dirname(sys.executable))}:
        hits = sorted(glob.glob(os.path.join(base, "lib", "libintelocl.so*")))
        if hits:
            return os.path.abspath(hits[0])
    return None


def enable() -> str | None:
    """Add Intel's runtime to OCL_ICD_FILENAMES (before the first OpenCL call).

    Returns the library path, or None when it is not installed."""
    lib = find_library()
    if lib is None:
        return None
    cur = [p for p in os.environ.get("OCL_ICD_FILENAMES", "").split(":") if p]
    if lib not in cur:
        os.environ["OCL_ICD_FILENAMES"] = ":".join(cur + [lib])
    return lib


def main() -> int:
    lib = find_library()
    if lib is None:
        print("Intel's OpenCL CPU runtime is not installed: pip install intel-opencl-rt intel-cmplr-lib-rt",
              file=sys.stderr)
        return 1
    env = dict(os.environ, OCL_ICD_FILENAMES=lib)
    code = ("import pyopencl as cl; print('\\n'.join(d.name + ' | ' + p.name for p in cl.get_platforms() "
            "for d in p.get_devices()))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    found = "Intel(R) OpenCL" in out.stdout
    print(f"export OCL_ICD_FILENAMES={lib}   # or: export {ENV_FLAG}=1")
    print(("# check: Intel device found:\n" if found else "# check FAILED, devices seen:\n")
          + "\n".join("#   " + s for s in out.stdout.splitlines()) + (out.stderr and "\n# " + out.stderr.strip()))
    return 0 if found else 1


if __name__ == "__main__":
    sys.exit(main())
