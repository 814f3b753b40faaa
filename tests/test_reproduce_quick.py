"""scripts/reproduce_paper.py: every figure label of the paper has a script,
and a cheap --quick subset really writes its PNGs."""
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPT = os.path.join(ROOT, "scripts", "reproduce_paper.py")

#: the \label{} of every figure of the paper (000_51673272531e6030.txt)
PAPER_LABELS = ["f:bc", "f:quasi", "f:2per_stab", "f:param", "f:orbits", "f:doubling", "f:stab", "fig:mixed",
                "fig:parabolic_vs_islands", "fig:parabolic_and_ergodic", "fig:parabolic_and_ergodic2",
                "fig:parameter_space"]


def _run(*args, timeout=120):
    env = dict(os.environ, PYBILL_PROGRESS="0", MPLBACKEND="Agg")
    return subprocess.run([sys.executable, SCRIPT, *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout, env=env)


def test_list_has_a_script_for_every_paper_label():
    r = _run("--list")
    assert r.returncode == 0, r.stdout + r.stderr
    rows = {ln.split()[0]: ln for ln in r.stdout.splitlines() if ln.strip()}
    for label in PAPER_LABELS:
        assert label in rows, f"{label} not listed"
        assert rows[label].rstrip().endswith("[ok]"), rows[label]
        script = rows[label].split()[1]
        assert os.path.isfile(os.path.join(ROOT, script)), script


def test_quick_subset_writes_pngs(tmp_path):
    stems = ["fig_bc", "fig_orbits_2per_stab", "fig_lwd_mixed"]
    r = _run("--quick", "--only", ",".join(stems), "--out", str(tmp_path))
    assert r.returncode == 0, r.stdout + r.stderr
    for png in ("fig_bc.png", "fig_orbits_2per_stab.png", "fig_lwd_mixed.png"):
        p = tmp_path / png
        assert p.is_file(), png
        with open(p, "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n", png
        assert p.stat().st_size > 20_000, (png, p.stat().st_size)  # a drawn figure, not an empty canvas
    assert (tmp_path / "fig_lwd_mixed.npz").is_file()  # the LWD run's data beside its figure
    assert r.stdout.count("ok ") == len(stems), r.stdout


def test_unknown_only_is_refused(tmp_path):
    r = _run("--only", "fig_nope", "--out", str(tmp_path))
    assert r.returncode != 0 and "fig_nope" in (r.stdout + r.stderr)
