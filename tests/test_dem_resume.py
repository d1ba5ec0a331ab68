"""A run stopped by Ctrl-C and by kill -9, then resumed, ends bitwise identical to an uninterrupted run.

examples/tiny.toml runs in a subprocess with checkpoints every 0.2 s of wall time
($DISCFORCE_CHECKPOINT_WALL_S). It is interrupted twice: by SIGINT (Ctrl-C: the run writes a checkpoint,
exits 130 and names the resume command) while the bed is being prepared, and, after a first resume, by
SIGKILL (no goodbye: the last wall-clock checkpoint is all there is) while the disc runs. A second
``discforce dem resume`` finishes it. summary.json and forces.csv must equal the uninterrupted run's
byte for byte (summary.json: all but its ``timing``, the wall time, see deterministic_summary).
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from discforce.dem.scenarios.disc_run import start_run

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "examples" / "tiny.toml"
CLI = [sys.executable, "-c", "import sys; from discforce.cli import main; sys.exit(main())"]


def deterministic_summary(folder: Path) -> bytes:
    """summary.json as it would be written without its ``timing`` object (wall and engine time, the one
    part that differs between two runs): json.dumps with the indent of write_summary, so equal bytes
    here are equal bytes of every other line of the file. The timing must be there and positive."""
    s = json.loads((folder / "summary.json").read_text())
    timing = s.pop("timing")
    assert timing["wall_s"] > 0.0 and timing["particle_steps_per_s"] > 0.0
    return (json.dumps(s, indent=2) + "\n").encode()


def _env():
    env = dict(os.environ)
    env["DISCFORCE_CHECKPOINT_WALL_S"] = "0.2"
    return env


def _stage(folder: Path):
    try:
        d = json.loads((folder / "checkpoint.json").read_text())
    except (OSError, ValueError):
        return None
    return d["state"]["stage"], d["state"]["done"]


def _start_and_stop(cmd, folder: Path, when, sig, timeout=120.0):
    """Start ``cmd``; once ``when(stage, done)`` holds for a checkpoint, send ``sig``; return (rc, stderr)."""
    # the child takes SIGINT as a terminal would deliver it, even where this suite runs as a background job
    # of a non-interactive shell (which starts its commands with SIGINT ignored, inherited by the child)
    p = subprocess.Popen(cmd, cwd=ROOT, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    t0 = time.monotonic()
    sent = False
    while p.poll() is None and time.monotonic() - t0 < timeout:
        st = _stage(folder)
        if st is not None and when(*st):
            p.send_signal(sig)
            sent = True
            break
        time.sleep(0.02)
    out, err = p.communicate(timeout=timeout)
    assert sent, f"the run ended before it could be stopped (rc {p.returncode}): {err}"
    return p.returncode, err


@pytest.mark.slow
def test_interrupted_and_killed_run_resumes_bitwise(tmp_path):
    ref = tmp_path / "ref"
    start_run(TINY, ref, show=False)

    run = tmp_path / "run"
    rc, err = _start_and_stop(CLI + ["dem", "run", str(TINY), "--out", str(run)], run,
                              lambda stage, done: stage in ("settle", "compact"), signal.SIGINT)
    assert rc == 130, err
    assert f"discforce dem resume {run}" in err
    assert not (run / "summary.json").exists()

    rc, err = _start_and_stop(CLI + ["dem", "resume", str(run)], run,
                              lambda stage, done: stage == "run" and done > 0, signal.SIGKILL)
    assert rc == -signal.SIGKILL
    assert not (run / "summary.json").exists()

    done = subprocess.run(CLI + ["dem", "resume", str(run), "--json"], cwd=ROOT, env=_env(), capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == json.loads((run / "summary.json").read_text())
    assert deterministic_summary(run) == deterministic_summary(ref)
    assert (run / "forces.csv").read_bytes() == (ref / "forces.csv").read_bytes()
    assert (run / "furrow.csv").read_bytes() == (ref / "furrow.csv").read_bytes()
    assert (run / "snapshots" / "run.pvd").read_bytes() == (ref / "snapshots" / "run.pvd").read_bytes()


def test_resume_of_a_folder_that_is_not_a_run(tmp_path, capsys):
    from discforce.cli import main

    assert main(["dem", "resume", str(tmp_path)]) == 2  # a user mistake (README: exit 2)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a run folder" in err[0]


def _tiny_bed_toml() -> str:
    """tiny.toml's inline bed as a bed scenario."""
    lines = ['kind = "bed"']
    in_bed = False
    for line in TINY.read_text().splitlines():
        if line.startswith("["):
            in_bed = line.startswith("[bed")
            if line.strip() == "[bed]":
                continue
            line = "[" + line[len("[bed."):] if in_bed else line
        if in_bed:
            lines.append(line)
    return "\n".join(lines) + "\n"


@pytest.mark.slow
def test_interrupted_bed_resumes_bitwise(tmp_path):
    from discforce.dem.scenarios.bed import start_bed

    cfg = tmp_path / "bed.toml"
    cfg.write_text(_tiny_bed_toml())
    ref = start_bed(cfg, tmp_path / "ref", show=False)
    run = tmp_path / "run"
    rc, err = _start_and_stop(CLI + ["dem", "bed", str(cfg), "--out", str(run)], run,
                              lambda stage, done: stage in ("compact", "hold", "release", "relax"), signal.SIGINT)
    assert rc == 130, err
    assert not (run / "bed.json").exists()
    done = subprocess.run(CLI + ["dem", "resume", str(run), "--json"], cwd=ROOT, env=_env(), capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == ref.report
    assert (run / "bed.json").read_bytes() == (tmp_path / "ref" / "bed.json").read_bytes()
    assert (run / "bed.bin").read_bytes() == (tmp_path / "ref" / "bed.bin").read_bytes()
    assert not (run / "checkpoint.bin").exists()
