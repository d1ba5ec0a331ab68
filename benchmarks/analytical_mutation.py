"""Mutation run over the analytical model: which one-line changes of the code do the tests not notice?

Uses mutmut (``pip install -e ".[mutation]"``) on a copy of the checkout, so the working tree is never
touched: every mutant (a flipped sign, a changed constant, a swapped operator, ...) of the listed
modules is run against the analytical tests, and the survivors are printed with their diffs. Not part
of the test suite (it takes tens of minutes on 2 cores).

    python benchmarks/analytical_mutation.py [--modules model.py,slip.py] [--out mutation-report.txt]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# the model's own code and the factor provider (planar wedge, curved blend); the stress-characteristics
# solver has its own closed-form tests and its mutants cost a solve each, so it is left to a separate,
# longer run (--modules stress_characteristics.py)
MODULES = ("disc_geometry.py", "element_integration.py", "rotation.py", "partition.py", "model.py",
           "active_part.py", "slip.py", "face_reaction.py", "edge_bevel.py", "furrow_wall.py", "accumulation.py",
           "bearing.py", "full_model.py", "root_bracket.py", "vectorised.py", "passive_failure.py", "rim_land.py")
# quickest to fail first (pytest -x stops at the first failure)
TESTS = ("tests/test_analytical_paper_regression.py", "tests/test_analytical_paper_equations.py",
         "tests/test_disc_model.py", "tests/test_analytical_full_mode.py", "tests/test_disc_geometry.py",
         "tests/test_analytical_spin_balance.py", "tests/test_analytical_terms.py", "tests/test_rim_land.py")
# tests that check a module directly, run first for it
_FULL = ("tests/test_analytical_terms.py", "tests/test_analytical_full_mode.py")
MODULE_TESTS = {"passive_failure.py": ("tests/test_passive_failure.py", "tests/test_analytical_factor_table.py"),
                "disc_geometry.py": ("tests/test_disc_geometry.py",),
                "root_bracket.py": ("tests/test_analytical_spin_balance.py",),
                "rim_land.py": ("tests/test_rim_land.py",),
                **{m: _FULL for m in ("edge_bevel.py", "furrow_wall.py", "accumulation.py", "face_reaction.py",
                                      "full_model.py", "bearing.py")}}


def _counts(work: Path) -> dict:
    import sqlite3

    try:
        con = sqlite3.connect(work / ".mutmut-cache")
        return dict(con.execute("select status, count(*) from Mutant group by status").fetchall())
    except sqlite3.Error:
        return {}


# mutmut 2.5 replaces its worker process after every 100 mutants; here the new worker has twice never
# reported back (mutmut then waits for ever). One worker for the whole module avoids that; the watchdog
# below restarts mutmut should it stall anyway.
_NO_CYCLE = ("import sys, mutmut; mutmut.CYCLE_PROCESS_AFTER = 10**9; from mutmut.__main__ import climain; "
             "sys.argv[0] = 'mutmut'; sys.exit(climain())")


def _tested(work: Path) -> int:
    return sum(v for k, v in _counts(work).items() if k != "untested")


def _run_watched(cmd: list[str], work: Path, env: dict, stall_s: float) -> tuple[str, str]:
    """Run mutmut; stop it when no mutant has finished for ``stall_s`` seconds.

    mutmut 2.5 can wait for ever on a worker process that has gone (seen here once, after about
    70 mutants); run again, it skips the mutants its cache already holds, so a restart resumes."""
    import signal
    import time

    with tempfile.TemporaryFile("w+") as log:
        proc = subprocess.Popen(cmd, cwd=work, env=env, stdout=log, stderr=subprocess.STDOUT, text=True,
                                start_new_session=True)
        last, seen = time.monotonic(), _tested(work)
        while True:
            try:
                proc.wait(timeout=15)
                status = "done"
                break
            except subprocess.TimeoutExpired:
                now = _tested(work)
                if now != seen:
                    last, seen = time.monotonic(), now
                elif time.monotonic() - last > stall_s:
                    os.killpg(proc.pid, signal.SIGTERM)  # mutmut and its workers: its own session
                    try:
                        proc.wait(timeout=30)
                    except subprocess.TimeoutExpired:
                        os.killpg(proc.pid, signal.SIGKILL)
                        proc.wait()
                    status = "stalled"
                    break
        log.seek(0)
        return status, log.read()


def _restore_after_crash(copy: Path, original: Path) -> int | None:
    """mutmut 2.5 sometimes stops with "Attribute Mutant.line is required" while a mutant is applied,
    and leaves the module mutated: a restart would then mutate a mutant. Put the original back with the
    line that differed marked ``# pragma: no mutate`` (mutmut's own marker) and return its number
    (1-based), or None if the copy is not mutated."""
    now, orig = copy.read_text().splitlines(), original.read_text().splitlines()
    if len(now) != len(orig):  # not a one-line mutant: the original back as it is
        copy.write_text(original.read_text())
        return None
    diff = [i for i, (a, b) in enumerate(zip(now, orig)) if a != b and "# pragma: no mutate" not in a]
    if not diff:
        return None
    lines = [a if "# pragma: no mutate" in a else b for a, b in zip(now, orig)]  # earlier marks kept
    lines[diff[0]] = orig[diff[0]] + "  # pragma: no mutate"
    copy.write_text("\n".join(lines) + "\n")
    return diff[0] + 1


def survivors(results: str) -> list[int]:
    """Mutant ids listed under "Survived" in ``mutmut results`` (ids and ranges such as 12-14)."""
    if "Survived" not in results:
        return []
    section = results.split("Survived", 1)[1].splitlines()[1:]
    ids: list[int] = []
    for line in section:
        if line.startswith(("Timed out", "Suspicious", "Skipped", "Untested", "Killed")):
            break
        if line.startswith("----"):
            continue
        for tok in line.replace(",", " ").split():
            if "-" in tok and all(p.isdigit() for p in tok.split("-")):
                a, b = (int(p) for p in tok.split("-"))
                ids += list(range(a, b + 1))
            elif tok.isdigit():
                ids.append(int(tok))
    return ids


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--modules", default=",".join(MODULES), help="modules of python/discforce/analytical")
    ap.add_argument("--out", type=Path, default=Path("mutation-report.txt"))
    ap.add_argument("--keep", action="store_true", help="keep the copy (its .mutmut-cache) and print where")
    ap.add_argument("--stall", type=float, default=300.0, help="seconds without a finished mutant before "
                    "mutmut is restarted")
    ap.add_argument("--restarts", type=int, default=3, help="restarts per module after a stall")
    args = ap.parse_args()
    if shutil.which("mutmut") is None and not (Path(sys.executable).parent / "mutmut").exists():
        sys.exit("mutmut is not installed: pip install -e '.[mutation]'")
    mutmut = shutil.which("mutmut") or str(Path(sys.executable).parent / "mutmut")

    work = Path(tempfile.mkdtemp(prefix="discforce-mutation-"))
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    for f in files:
        if f.startswith(("python/", "tests/", "examples/")) or f in ("pyproject.toml",):
            dst = work / f
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / f, dst)
    for so in (ROOT / "python" / "discforce").glob("_core*.so"):  # the built extension, if any
        shutil.copy2(so, work / "python" / "discforce" / so.name)
    # mutmut 2 counts only exit code 1 as "killed"; a mutant that breaks the import makes pytest exit
    # with 2 (collection error), so every failure is mapped to 1.
    # no bytecode: a mutant of the same length written within the second would reuse a stale .pyc
    env = os.environ | {"PYTHONPATH": str(work / "python"), "DISCFORCE_CACHE_DIR": str(work / ".factor-cache"),
                        "MPLBACKEND": "Agg", "PYTHONDONTWRITEBYTECODE": "1"}
    # one mutmut run per module, each with its own cache: a crash of mutmut 2.5 on one file
    # ("Mutant.line is required") then costs that file only
    # one core: no BLAS threads (the machine is shared)
    env |= {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    lines = []
    for m in args.modules.split(","):
        tests = [t for t in MODULE_TESTS.get(m, ()) + TESTS if (work / t).exists()]
        tests = list(dict.fromkeys(tests))
        runner = f"bash -c '{sys.executable} -m pytest -x -q -p no:cacheprovider {' '.join(tests)} || exit 1'"
        cache = work / ".mutmut-cache"
        cache.unlink(missing_ok=True)
        cmd = [sys.executable, "-c", _NO_CYCLE, "run", "--paths-to-mutate", f"python/discforce/analytical/{m}",
               "--runner", runner, "--tests-dir", "tests", "--no-progress"]
        crashed = False
        skipped: list[int] = []
        for _ in range(args.restarts + 1):
            status, text = _run_watched(cmd, work, env, args.stall)
            crashed = "Traceback" in text
            if crashed:
                line = _restore_after_crash(work / "python/discforce/analytical" / m,
                                            ROOT / "python/discforce/analytical" / m)
                if line is not None:
                    skipped.append(line)
                    print(f"     {m}: mutmut stopped on line {line}; restored, that line left out, "
                          "restarted (it resumes)", flush=True)
                    continue
            if status != "stalled":
                break
            print(f"     {m}: no mutant finished in {args.stall:g} s; mutmut restarted (it resumes)", flush=True)
        results = subprocess.run([mutmut, "results"], cwd=work, env=env, capture_output=True, text=True).stdout
        counts = _counts(work)
        head = (f"==== {m}: {counts}" + (" (mutmut stopped with an error part-way)" if crashed else "")
                + (f" (lines left out after mutmut stopped on them: {skipped}; try their mutants by hand)"
                   if skipped else ""))
        print(head, flush=True)
        lines.append(head)
        for i in survivors(results):
            shown = subprocess.run([mutmut, "show", str(i)], cwd=work, env=env, capture_output=True,
                                   text=True).stdout
            lines.append(shown)
            print(shown, flush=True)
        args.out.write_text("\n".join(lines))  # what is done so far, should the run be stopped
        shutil.copy2(cache, work / f".mutmut-cache-{m}") if cache.exists() else None
    text = "\n".join(lines)
    args.out.write_text(text)
    print(text)
    if args.keep:
        print(f"copy kept in {work}")
    else:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
