"""A laboratory test stopped by SIGTERM (a checkpoint is written) and resumed ends as an uninterrupted run.

A two-sample direct shear (soil on soil and soil on steel at small scale, 10 mm spheres, Y = 1e5 Pa)
runs in a subprocess with a checkpoint at every decision ($DISCFORCE_CHECKPOINT_WALL_S = 0); it is
stopped while its first sample shears, resumed with ``discforce dem resume``, and its summary.json must
equal the uninterrupted run's: the engine's checkpoints continue bitwise and the lab's decisions are
taken at the runner's boundaries only.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-c", "import sys; from discforce.cli import main; sys.exit(main())"]
CONFIG = """kind = "lab-shear"
psd = { kind = "mono", radius = "10 mm" }
box_diameter = "150 mm"
box_height = "80 mm"
normal_stresses = ["4 kPa", "8 kPa", "12 kPa"]
shear_displacement = "10 mm"
[preparation]
compact_speed = "0.3 m/s"
[contact.soil]
yield_strength = 1e5
"""


def _stage(folder: Path):
    try:
        d = json.loads((folder / "checkpoint.json").read_text())
    except (OSError, ValueError):
        return None
    return d["state"]["stage"], d["state"]["data"].get("sample")


@pytest.mark.slow
def test_a_stopped_shear_test_resumes_to_the_same_summary(tmp_path):
    cfg = tmp_path / "shear.toml"
    cfg.write_text(CONFIG)
    env = {**os.environ, "DISCFORCE_CHECKPOINT_WALL_S": "0"}
    straight = tmp_path / "straight"
    subprocess.run([*CLI, "dem", "lab", "shear", str(cfg), "--out", str(straight)], cwd=ROOT, env=env, check=True,
                   capture_output=True)
    folder = tmp_path / "stopped"
    p = subprocess.Popen([*CLI, "dem", "lab", "shear", str(cfg), "--out", str(folder)], cwd=ROOT, env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    sent = False
    while p.poll() is None and time.monotonic() - t0 < 300:
        st = _stage(folder)
        if st is not None and st[0] == "shear" and st[1] == "soil:8000:0":
            p.send_signal(signal.SIGTERM)
            sent = True
            break
        time.sleep(0.02)
    _, err = p.communicate(timeout=300)
    assert sent, f"the run ended before it could be stopped: {err}"
    assert p.returncode == 143 and "resume" in err
    assert json.loads((folder / "samples.json").read_text()).keys() == {"soil:4000:0"}
    r = subprocess.run([*CLI, "dem", "resume", str(folder), "--json"], cwd=ROOT, env=env, capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    assert json.loads((folder / "summary.json").read_text()) == json.loads((straight / "summary.json").read_text())
