"""Every file is written whole or not at all (pkm_pin.files.atomic_write), and Ctrl-C or
SIGTERM stops any command with exit 130 / 143 and one line on stderr (pkm_pin.interrupts)."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from children import default_sigint

from pkm_pin.cli import main
from pkm_pin.files import atomic_write

ROOT = Path(__file__).resolve().parents[1]


def test_a_failed_write_leaves_the_old_file_and_no_part(tmp_path):
    path = tmp_path / "out.csv"
    path.write_text("old\n")

    def half(p):
        p.write_text("new, but")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        atomic_write(path, half)
    assert path.read_text() == "old\n" and sorted(tmp_path.iterdir()) == [path]
    assert atomic_write(path, lambda p: p.write_text("new\n")) == path
    assert path.read_text() == "new\n" and sorted(tmp_path.iterdir()) == [path]


def test_an_interrupted_command_exits_130_in_one_line(monkeypatch, capsys, tmp_path):
    import pkm_pin.cli.elastic as elastic

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(elastic, "cmd_modes", interrupted)
    assert main(["modes", "ur5"]) == 128 + signal.SIGINT
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("pkm-pin: modes interrupted by SIGINT") and "Traceback" not in err


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
@pytest.mark.parametrize("stop", [signal.SIGTERM, signal.SIGINT])
def test_a_long_motion_stops_on_a_signal_and_writes_nothing_half(tmp_path, stop):
    csv = tmp_path / "motion.csv"
    argv = [sys.executable, "-m", "pkm_pin", "dynamics", "ur5", "--from", "0 -1 1 0 0 0"]
    argv += ["--to", "1 -1 1 0 0 0", "--frame", "tool0", "--duration", "60", "--dt", "0.001"]
    argv += ["--csv", str(csv)]
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    p = subprocess.Popen(
        argv, stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT, preexec_fn=default_sigint
    )
    try:
        deadline = time.monotonic() + 120
        for line in p.stderr:  # the spec note comes before the motion's work
            if "note:" in line or time.monotonic() > deadline:
                break
        time.sleep(1.0)
        p.send_signal(stop)
        code = p.wait(timeout=60)
        rest = p.stderr.read()
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert code == 128 + stop, rest
    assert f"dynamics interrupted by {signal.Signals(stop).name}" in rest
    assert "Traceback" not in rest and not csv.exists()
    assert not list(tmp_path.glob(".*partial*"))


def test_output_paths_are_checked_before_the_work(tmp_path, capsys):
    folder = tmp_path / "taken.png"
    folder.mkdir()
    locked = tmp_path / "locked.npz"
    locked.write_text("")
    locked.chmod(0o444)
    for argv, words in (
        (["frf", "ur5", "--frame", "tool0", "--plot", str(folder)], "a folder of that name"),
        (["export", "ur5", "--out", str(tmp_path / "m.txt")], "must end in"),
        (["export", "ur5", "--out", str(tmp_path / "no" / "m.npz")], "does not exist"),
    ):
        assert main(argv) == 2
        assert words in capsys.readouterr().err
    if os.geteuid() != 0:  # root writes anyway: the check would rightly let it
        assert main(["export", "ur5", "--out", str(locked)]) == 2
        assert "not writable" in capsys.readouterr().err


def test_a_late_write_failure_falls_back_or_is_one_error(monkeypatch, capsys, tmp_path):
    """A plot that cannot be written where asked (disk full) goes to a temporary folder, said
    on stderr; when that fails too, one error line, exit 2, never a traceback."""
    import errno

    import pkm_pin.output.plots as plots

    out = tmp_path / "frf.png"
    real = plots.plot_frf

    def full_here(h, path):
        if Path(path).parent == tmp_path:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real(h, path)

    monkeypatch.setattr(plots, "plot_frf", full_here)
    argv = ["frf", "ur5", "--frame", "tool0", "--plot", str(out)]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "could not write --plot" in err and "written to" in err and not out.exists()

    def full(h, path):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(plots, "plot_frf", full)
    assert main(argv) == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.startswith("pkm-pin: error: No space left on device") and "Traceback" not in last


def test_export_falls_back_whole_and_leaves_no_part(monkeypatch, capsys, tmp_path):
    """``export --out m.mtx`` writes five files; a disk that fills on the third leaves no
    ``.partial`` file and no file of the broken set beside the request, and every file lands
    in the fallback folder."""
    import errno

    import scipy.io as sio

    real = sio.mmwrite
    calls = []

    def full_here(target, a, **kw):
        calls.append(Path(target))
        if Path(target).parent == tmp_path and len(calls) == 2:
            raise OSError(errno.ENOSPC, "No space left on device", str(target))
        return real(target, a, **kw)

    monkeypatch.setattr(sio, "mmwrite", full_here)
    assert main(["export", "ur5", "--out", str(tmp_path / "m.mtx"), "--json"]) == 0
    out = capsys.readouterr()
    assert "could not write --out" in out.err and "written to" in out.err
    assert sorted(tmp_path.iterdir()) == []  # no part and no file of the broken set
    import json

    files = [Path(f) for f in json.loads(out.out)["files"]]
    assert len(files) == 5 and all(f.exists() and f.parent != tmp_path for f in files)
    assert {f.name for f in files} >= {"m_K.mtx", "m_M.mtx", "m_nodes.txt"}


def test_outputs_are_probed_before_the_work(tmp_path, capsys):
    """A FIFO at the path, a folder nobody can write in (even root: /proc), two options
    naming one file, an --html of the wrong type or in a missing folder: refused up front."""
    fifo = tmp_path / "pipe.png"
    os.mkfifo(fifo)
    for argv, words in (
        (["frf", "ur5", "--frame", "tool0", "--plot", str(fifo)], "not a regular file"),
        (["export", "ur5", "--out", "/proc/m.npz"], "cannot write in folder '/proc'"),
        (
            [
                "modes",
                "ur5",
                "--plot",
                str(tmp_path / "a.png"),
                "--energy-plot",
                str(tmp_path / "a.png"),
            ],
            "--plot and --energy-plot both write",
        ),
        (["animate", "ur5", "--html", str(tmp_path / "a.png")], "must end in .html"),
        (["animate", "ur5", "--html", str(tmp_path / "no" / "a.html")], "does not exist"),
    ):
        assert main(argv) == 2, argv
        last = capsys.readouterr().err.strip().splitlines()[-1]
        assert words in last, (argv, last)
    assert fifo.exists() and not fifo.is_file()  # left as it was


def test_inputs_of_animate_and_optimize_are_bounded(tmp_path, capsys):
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 5000 + "]" * 5000)
    many = tmp_path / "many.json"
    many.write_text("[" + ",".join(["[0, -1, 1, 0, 0, 0]"] * 1001) + "]")
    opt = [
        "optimize",
        "ur5",
        "--vary",
        "defaults.section.outer_diameter=0.04..0.12",
        "--subject-to",
        "f1>=40",
        "--no-progress",
        "--poses",
    ]
    for argv, words in (
        (
            ["animate", "ur5", "--motion", "/dev/zero", "--html", str(tmp_path / "m.html")],
            "not a regular file",
        ),
        (
            ["animate", "ur5", "--motion", str(deep), "--html", str(tmp_path / "m.html")],
            "nested too deep",
        ),
        (
            ["animate", "ur5", "--modes", "1-100000000", "--html", str(tmp_path / "m.html")],
            "at most 10000 modes",
        ),
        (
            ["animate", "ur5", "--modes", "1-9999", "--html", str(tmp_path / "m.html")],
            "only 144 degrees of freedom",
        ),
        ([*opt, str(deep)], "nested too deep"),
        ([*opt, str(many)], "1001 configurations, at most 1000"),
    ):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert words in err.strip().splitlines()[-1] and "Traceback" not in err, (argv, err)
