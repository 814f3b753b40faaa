"""``pybill lwd`` on the OpenCL engine: the file, the plot, errors, the
--out / --resume / --overwrite rules, and --resume after an interruption
giving exactly the uninterrupted run."""
import numpy as np
import pytest

import pybill.lwd.driver as driver
import pybill.lwd.steppers as steppers
from pybill.cli import main as cli
from population_kit import engine


def main(argv):
    """``pybill ARGV`` in this process, on the suite's shared engine (a parameter, not a global)."""
    return cli.main(argv, engine=engine())


ARGS = ["lwd", "0.6", "1.6", "--alpha", "-1", "--walkers", "40", "--steps", "120", "--tau", "2",
        "--seed", "3", "--checkpoint", "20", "--history", "30", "--quiet"]


def _load(path):
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


@pytest.mark.slow
def test_file_holds_results_and_parameters(tmp_path):
    out, png = tmp_path / "run.npz", tmp_path / "lwd.png"
    assert main(ARGS + ["--out", str(out), "--plot", str(png)]) == 0
    z = _load(out)
    assert z["k"].shape == (40,) and z["p"].shape == (40,)
    assert z["history_k"].shape == (30, 40) and z["history_p"].shape == (30, 40)
    assert np.array_equal(z["history_slots"], np.arange(40))
    assert z["ess"].shape == (60, 1) and np.all((z["ess"] >= 1) & (z["ess"] <= 40))
    assert z["ancestors"].shape == (60, 1) and np.all(np.diff(z["ancestors"][:, 0]) <= 0)
    assert z["Lambda"].shape == (1,) and z["log_mean_w"].shape == (60, 1)
    assert float(z["alpha"]) == -1.0 and int(z["n_walkers"]) == 40 and int(z["tau"]) == 2
    assert int(z["seed"]) == 3 and int(z["steps"]) == 120 and float(z["eps"]) == 1e-3
    assert str(z["version"]) == __import__("pybill").__version__ and str(z["table"]) == "squash:0.6,1.6"
    assert bool(z["complete"]) and int(z["block"]) == 60 and int(z["step"]) == 120
    lam = z["log_mean_w"][int(z["warmup"]):, 0].sum() / ((60 - int(z["warmup"])) * 2)
    assert z["Lambda"][0] == pytest.approx(lam, rel=1e-12)
    # the history's last row: the walkers before the last resampling, whose
    # clones are the final walkers (every final point is one of that row's)
    assert np.all(np.isin(z["k"], z["history_k"][-1])) and np.all(np.isin(z["p"], z["history_p"][-1]))
    assert png.stat().st_size > 10000 and png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("path", ["device-blocks", "per-block"])
def test_resume_after_interruption_equals_uninterrupted_run(tmp_path, monkeypatch, path):
    """Interrupted inside block 37 (the last checkpoint, block 30, stays),
    resumed: the uninterrupted run, bit for bit -- whole blocks on the device
    (launches of <= 10 blocks, ending on the checkpoints) or block by block."""
    if path == "per-block":
        monkeypatch.setattr(driver, "DEVICE_BLOCKS_MAX_WALKERS", 0)
    full, cut = tmp_path / "full.npz", tmp_path / "cut.npz"
    assert main(ARGS + ["--out", str(full)]) == 0
    name = "block_uniforms" if path == "device-blocks" else "GroupUniforms"
    real = getattr(steppers, name)  # (the strategies draw the uniforms)
    calls = {"n": 0}

    def interrupt(*a, **kw):  # (the 4th launch, blocks 31-40, or block 37)
        calls["n"] += 1
        if calls["n"] == (4 if path == "device-blocks" else 37):
            raise KeyboardInterrupt
        return real(*a, **kw)

    monkeypatch.setattr(steppers, name, interrupt)
    assert main(ARGS + ["--out", str(cut)]) == 130
    z = _load(cut)
    assert int(z["block"]) == 30 and not bool(z["complete"]) and z["ess"].shape == (30, 1)
    monkeypatch.setattr(steppers, name, real)
    assert main(ARGS + ["--out", str(cut), "--resume"]) == 0
    a, b = _load(full), _load(cut)
    for key in ("Lambda", "k", "p", "v", "ids", "history_k", "history_p", "ess", "log_mean_w", "ancestors",
                "ancestor", "step", "block"):
        assert np.array_equal(a[key], b[key]), (key, [k for k in a if a[k].dtype.kind != "U" and not np.array_equal(a[k], b[k])])
    # resuming a finished run changes nothing
    assert main(ARGS + ["--out", str(cut), "--resume"]) == 0
    assert np.array_equal(_load(cut)["k"], a["k"])


@pytest.mark.slow
def test_stadium_by_table_spec(tmp_path):
    out = tmp_path / "s.npz"
    assert main(["lwd", "--table", "stadium", "--alpha", "1", "--walkers", "20", "--steps", "30", "--quiet",
                 "--out", str(out)]) == 0
    z = _load(out)
    assert str(z["table"]) == "stadium" and z["Lambda"][0] > 0.3


@pytest.mark.parametrize("extra, msg", [
    (["--steps", "121"], "multiple of --tau"),
    (["--walkers", "0"], "--walkers"),
    (["--table", "stadium"], "either B C or --table"),
])
def test_bad_arguments_are_one_line_errors(tmp_path, capsys, extra, msg):
    args = ARGS + ["--out", str(tmp_path / "x.npz")] + extra
    assert main(args) == 2
    assert msg in capsys.readouterr().err


def test_resume_with_other_parameters_is_refused(tmp_path, capsys):
    out = tmp_path / "r.npz"
    assert main(ARGS + ["--out", str(out)]) == 0
    args = [a if a != "-1" else "1" for a in ARGS]
    assert main(args + ["--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err
    assert "holds a run with --alpha -1.0, not --alpha 1.0" in err  # the stored value, exactly
    args = [a if a != "40" else "41" for a in ARGS]
    assert main(args + ["--out", str(out), "--resume"]) == 2
    assert "holds a run with --walkers 40, not --walkers 41" in capsys.readouterr().err


def test_out_exists_needs_resume_or_overwrite(tmp_path, capsys):
    out = tmp_path / "o.npz"
    assert main(ARGS + ["--out", str(out), "--resume"]) == 2  # nothing to resume
    assert "does not exist" in capsys.readouterr().err and not out.exists()
    assert main(ARGS + ["--out", str(out)]) == 0
    first = _load(out)
    assert main(ARGS + ["--out", str(out)]) == 2
    assert "--resume" in capsys.readouterr().err and np.array_equal(_load(out)["k"], first["k"])
    assert main([a if a != "3" else "4" for a in ARGS] + ["--out", str(out), "--overwrite"]) == 0
    again = _load(out)
    assert int(again["seed"]) == 4 and not np.array_equal(again["k"], first["k"])
    assert main(ARGS + ["--out", str(out), "--resume", "--overwrite"]) == 2  # one or the other (argparse)
    assert "not allowed" in capsys.readouterr().err


def test_history_walkers_sample(tmp_path):
    """A sample of 7 recorded walkers: the same run, and its history is the
    full history's columns at the sampled slots."""
    out, full = tmp_path / "h.npz", tmp_path / "all.npz"
    assert main(ARGS + ["--out", str(out), "--history-walkers", "7"]) == 0
    assert main(ARGS + ["--out", str(full), "--history-walkers", "all"]) == 0
    z, a = _load(out), _load(full)
    sl = z["history_slots"]
    assert z["history_k"].shape == (30, 7) and sl.size == 7 and np.all(np.diff(sl) > 0)
    assert np.array_equal(a["history_slots"], np.arange(40)) and np.array_equal(z["k"], a["k"])
    assert np.array_equal(z["history_k"], a["history_k"][:, sl])
    assert np.array_equal(z["history_p"], a["history_p"][:, sl])
