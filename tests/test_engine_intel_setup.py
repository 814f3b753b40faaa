"""Intel runtime setup logic (no Intel runtime needed: a stand-in library path)."""
import os

from pybill.engine import intel_setup


def test_enable_points_the_icd_loader_at_the_library(tmp_path, monkeypatch):
    lib = tmp_path / "libintelocl.so"
    lib.write_bytes(b"")
    monkeypatch.setenv("PYBILL_INTEL_LIB", str(lib))
    monkeypatch.setenv("OCL_ICD_FILENAMES", "/some/other.so")
    assert intel_setup.find_library() == str(lib)
    assert intel_setup.enable() == str(lib)
    assert os.environ["OCL_ICD_FILENAMES"].split(":") == ["/some/other.so", str(lib)]
    intel_setup.enable()  # idempotent
    assert os.environ["OCL_ICD_FILENAMES"].split(":") == ["/some/other.so", str(lib)]


def test_missing_library_is_reported(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("PYBILL_INTEL_LIB", str(tmp_path / "nope.so"))
    monkeypatch.setattr(intel_setup.sys, "prefix", str(tmp_path))
    monkeypatch.setattr(intel_setup.sys, "base_prefix", str(tmp_path))
    monkeypatch.setattr(intel_setup.sys, "executable", str(tmp_path / "bin" / "python"))
    monkeypatch.delenv("OCL_ICD_FILENAMES", raising=False)
    assert intel_setup.find_library() is None
    assert intel_setup.enable() is None and "OCL_ICD_FILENAMES" not in os.environ
    assert intel_setup.main() == 1
    assert "pip install intel-opencl-rt" in capsys.readouterr().err
