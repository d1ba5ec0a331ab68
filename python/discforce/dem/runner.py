"""The one runner of every DEM scenario: stages, run folders, checkpoints, progress, exact resume.

Every scenario (bed, disc run, angle of repose, ...) advances its world through :class:`Runner`, which
steps in chunks, calls the scenario at each chunk boundary, shows a progress bar with the ETA and the
particle-steps per second (or writes progress lines when its output is not a terminal), and, for a run
with a folder, writes checkpoints every few minutes of wall time and on Ctrl-C or SIGTERM.

A run folder (``discforce dem bed`` or ``discforce dem run``) holds::

    .discforce-run.json  the marker, written first: a run folder of this kind (``--overwrite`` replaces only
                      a run folder of the same kind, never other files)
    .lock             the OS file lock of the process working in the folder (its PID inside)
    config.toml       the scenario as given (a byte copy): the folder alone is enough to resume
    run.json          how the run was started: scenario kind, command-line overrides, the config's own
                      folder (relative paths in it are taken from there), an external bed's path
    checkpoint.bin    the engine's checkpoint: the whole world (particles, contact history, bodies, time)
    checkpoint.json   the Python side at the same step: stage, step counters, last logged time, snapshot
                      counter, the bodies the world holds
    forces.csv        disc runs: force, torque, rpm and x of the disc (:mod:`discforce.io.tables`)
    snapshots/        ParaView frames (.vtp) and their series (run.pvd)
    initial.npz       disc runs: particle ids and positions when the disc was placed (throw, furrow)
    final.npz         disc runs: the same at the end (the summary is computed from the files alone)
    bed/              the bed (bed.bin + bed.json): prepared here for an inline bed
    furrow.csv        disc runs: surface height across the disc's path before and after
    summary.json      the result, written at the end

**Exact resume.** Every decision (stage ends, rest checks, compaction stop, log rows, snapshots) is
taken at a *boundary*, a step count ``step0 + k * chunk`` of the stage, from the world's state alone;
wall time only decides *when a checkpoint is written*, which does not change the state. A checkpoint
written between boundaries (Ctrl-C stops the engine within a chunk) records the last boundary handled,
and a resumed run first steps to the next boundary, so it takes the same decisions at the same steps
and ends bitwise identical to an uninterrupted run (the engine's checkpoints continue bitwise).

**Atomic pair.** ``checkpoint.bin`` and ``checkpoint.json`` are written as ``*.new`` and then renamed,
the engine's file first. A run killed between the two renames leaves a new ``checkpoint.bin`` beside the
old ``checkpoint.json`` and the new ``checkpoint.json.new``; :meth:`RunFolder.load` takes the state
whose step count equals the loaded world's, so it always resumes from a consistent pair.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import shutil
import signal
import sys
import time
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from discforce.config.threads import THREADS_ENV, threads_for
from discforce.dem.engine import BadCheckpointError, Shape, World, engine_version
from discforce.errors import ConfigError, DiscforceError

__all__ = [
    "RunFolder", "RunState", "Runner", "Interrupted", "ResumeError", "NotARunFolderError", "FolderInUseError",
    "StorageError", "checkpoint_interval", "threads_for",
    "CHECKPOINT_ENV", "THREADS_ENV", "STATE_FORMAT",
]

STATE_FORMAT = 1
MARKER = ".discforce-run.json"  # written first: this folder is a run folder, of this kind
LOCK = ".lock"  # the OS file lock of a run in progress (holds the PID)
_LOCKS: dict[str, tuple[int, int]] = {}  # folders this process holds: path -> (descriptor, depth)
CHECKPOINT_ENV = "DISCFORCE_CHECKPOINT_WALL_S"  # overrides the wall-clock checkpoint interval (s)


class Interrupted(Exception):
    """Ctrl-C or SIGTERM during a run: a checkpoint was written (for a run with a folder); the message
    says how to resume."""


class ResumeError(DiscforceError):
    """A run folder cannot be resumed (missing or inconsistent files); the message says why."""


class NotARunFolderError(ConfigError):
    """A folder given as a run folder is none (a user mistake: exit 2 on the command line)."""


class FolderInUseError(ConfigError):
    """Another process runs in this folder (it holds the folder's lock)."""


class StorageError(DiscforceError):
    """A file of a run could not be written (disk full, permissions); earlier files are kept."""


def checkpoint_interval(default_s: float) -> float:
    """Wall-clock seconds between checkpoints: ``$DISCFORCE_CHECKPOINT_WALL_S`` if set, else the default."""
    value = os.environ.get(CHECKPOINT_ENV)
    if value is None or not value.strip():
        return float(default_s)
    try:
        s = float(value)
    except ValueError:
        raise ResumeError(f"{CHECKPOINT_ENV} = {value!r}: expected seconds (a number)") from None
    if not s >= 0.0:
        raise ResumeError(f"{CHECKPOINT_ENV} = {value!r}: must be >= 0")
    return s


@dataclass(frozen=True)
class RunState:
    """Where a run stands. Replaced as a whole (never mutated), so an interrupt cannot leave it half-updated.

    stage: the stage's name; step0: the world's step count when it began; done: steps of the stage whose
    boundary has been handled; finished: its end condition was met at ``done``; data: JSON values the
    stages keep (times, counters, measurements).
    """

    stage: str
    step0: int
    done: int = 0
    finished: bool = False
    data: Mapping[str, Any] = field(default_factory=dict)

    def with_data(self, **updates: Any) -> "RunState":
        return replace(self, data={**self.data, **updates})

    def next(self, stage: str, step0: int, **updates: Any) -> "RunState":
        """The next stage, starting at world step ``step0``."""
        return RunState(stage=stage, step0=int(step0), done=0, finished=False, data={**self.data, **updates})

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["data"] = dict(self.data)
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "RunState":
        return cls(stage=str(d["stage"]), step0=int(d["step0"]), done=int(d["done"]),
                   finished=bool(d["finished"]), data=dict(d.get("data", {})))


def _write_json(path: Path, obj: Any) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj, indent=2, sort_keys=False) + "\n")
    os.replace(tmp, path)


class RunFolder:
    """The files of one run (see the module notes for the layout)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)

    # ------------------------------------------------------------ paths
    @property
    def config(self) -> Path:
        return self.path / "config.toml"

    @property
    def run_json(self) -> Path:
        return self.path / "run.json"

    @property
    def checkpoint_bin(self) -> Path:
        return self.path / "checkpoint.bin"

    @property
    def checkpoint_json(self) -> Path:
        return self.path / "checkpoint.json"

    @property
    def forces(self) -> Path:
        return self.path / "forces.csv"

    @property
    def snapshots(self) -> Path:
        return self.path / "snapshots"

    @property
    def initial(self) -> Path:
        return self.path / "initial.npz"

    @property
    def bed(self) -> Path:
        return self.path / "bed"

    @property
    def final(self) -> Path:
        return self.path / "final.npz"

    @property
    def furrow(self) -> Path:
        return self.path / "furrow.csv"

    @property
    def summary(self) -> Path:
        return self.path / "summary.json"

    # ------------------------------------------------------------ ownership
    @property
    def marker(self) -> Path:
        return self.path / MARKER

    def kind(self) -> str | None:
        """The kind of run this folder was made for (its marker file), or None if it is no run folder."""
        try:
            return str(json.loads(self.marker.read_text())["kind"])
        except (OSError, ValueError, KeyError, TypeError):
            return None

    def acquire(self) -> None:
        """Hold this folder's lock (an OS file lock, released when the process ends, however it ends);
        re-entrant within a process. Another process holding it is a :class:`FolderInUseError`."""
        key = str(self.path.resolve())
        held = _LOCKS.get(key)
        if held is not None:
            _LOCKS[key] = (held[0], held[1] + 1)
            return
        try:
            fd = os.open(self.path / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise StorageError(f"{self.path}: cannot open the lock file: {exc.strerror}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise FolderInUseError("run folder", str(self.path), f"in use by process {holder} (a run or resume "
                                   "is going on in it): wait for it to end, or stop it (its checkpoint is kept)") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        _LOCKS[key] = (fd, 1)

    def release(self) -> None:
        key = str(self.path.resolve())
        held = _LOCKS.get(key)
        if held is None:
            return
        fd, count = held
        if count > 1:
            _LOCKS[key] = (fd, count - 1)
            return
        del _LOCKS[key]
        os.close(fd)  # closing the descriptor releases the lock

    @contextmanager
    def lock(self):
        """``with folder.lock():`` hold the folder's lock for the block."""
        self.acquire()
        try:
            yield self
        finally:
            self.release()

    # ------------------------------------------------------------ creation
    def create(self, config_file: str | Path, info: Mapping[str, Any], overwrite: bool = False) -> None:
        """Start a new run folder (and hold its lock: the caller releases it): the marker first, then the
        config as given and run.json.

        An existing, non-empty folder is refused (it may hold a run to resume) unless ``overwrite``, and
        ``overwrite`` replaces only a run folder of the same kind, never other files; a folder another
        process works in is refused either way."""
        from discforce.errors import ConfigError

        kind = str(info.get("kind"))
        if self.path.exists() and not self.path.is_dir():
            raise ConfigError("--out", str(self.path), "is a file, not a folder")
        if self.path.is_dir() and any(self.path.iterdir()):
            mine = self.kind()
            if mine is None:
                raise ConfigError("--out", str(self.path), "exists, is not empty and is not a run folder: "
                                  "choose another folder (--overwrite replaces only a run folder)")
            if not overwrite:
                raise ConfigError("--out", str(self.path), "exists and is not empty: resume it with "
                                  f"'discforce dem resume {self.path}', choose another folder, or add "
                                  "--overwrite")
            if mine != kind:
                raise ConfigError("--out", str(self.path), f"is a {mine} run folder, not a {kind} one: "
                                  "--overwrite replaces only a run folder of the same kind")
            self.acquire()
            for entry in self.path.iterdir():  # everything but the lock, which this process holds
                if entry.name == LOCK:
                    continue
                shutil.rmtree(entry) if entry.is_dir() and not entry.is_symlink() else entry.unlink()
        else:
            try:
                self.path.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise ConfigError("--out", str(self.path), f"cannot create the folder: {exc.strerror}") from None
            self.acquire()
        try:
            _write_json(self.marker, {"kind": kind, "format": STATE_FORMAT})
            shutil.copyfile(config_file, self.config)
            _write_json(self.run_json, {"format": STATE_FORMAT, **info})
        except OSError as exc:
            raise StorageError(f"{self.path}: cannot write the run folder: {exc.strerror}") from None

    def update_info(self, **values: Any) -> None:
        """Add values to run.json."""
        _write_json(self.run_json, {**self.info(), **values})

    def info(self) -> dict[str, Any]:
        """run.json's content."""
        if not self.run_json.is_file() or not self.config.is_file():
            raise NotARunFolderError("run folder", str(self.path), "not a run folder (config.toml and run.json "
                                     "expected): give the --out folder of 'discforce dem bed' or 'dem run'")
        try:
            return json.loads(self.run_json.read_text())
        except (OSError, ValueError) as exc:
            raise NotARunFolderError("run folder", str(self.path), f"run.json is unreadable ({exc})") from None

    # ------------------------------------------------------------ checkpoints
    def save(self, world: World, state: RunState, bodies: str) -> None:
        """Write the engine's checkpoint and the state at the same step, as an atomic pair. A failed write
        (a full disk) leaves the previous pair as it was and raises :class:`StorageError`."""
        new_bin = self.checkpoint_bin.with_name("checkpoint.bin.new")
        new_json = self.checkpoint_json.with_name("checkpoint.json.new")
        try:
            world.save_checkpoint(str(new_bin))
            _write_json(new_json, {"format": STATE_FORMAT, "engine_version": engine_version(),
                                   "step": int(world.step_count), "time": float(world.time),
                                   "bodies": bodies, "state": state.as_dict()})
            os.replace(new_bin, self.checkpoint_bin)
            os.replace(new_json, self.checkpoint_json)
        except OSError as exc:
            for p in (new_bin, new_json):
                try:
                    p.unlink(missing_ok=True)
                except OSError:
                    pass
            reason = "no space left on the device" if exc.errno == errno.ENOSPC else (exc.strerror or str(exc))
            raise StorageError(f"{self.path}: checkpoint not written ({reason}); the previous checkpoint is "
                               "kept") from None

    def has_checkpoint(self) -> bool:
        return self.checkpoint_bin.is_file()

    def _candidates(self) -> list[dict[str, Any]]:
        out = []
        for p in (self.checkpoint_json.with_name("checkpoint.json.new"), self.checkpoint_json):
            try:
                d = json.loads(p.read_text())
            except (OSError, ValueError):
                continue
            if isinstance(d, dict) and d.get("format") == STATE_FORMAT:
                out.append(d)
        return out

    def load(self, shapes_for: Callable[[Mapping[str, Any]], Sequence[Shape]],
             threads: int) -> tuple[World, RunState, str]:
        """The world from checkpoint.bin, the state written with it, and which bodies it holds.

        ``shapes_for(record)`` gives the bodies' shapes in body order for a checkpoint.json record (its
        ``bodies`` names them; its ``state.data`` holds what the stages stored, e.g. the bin layout)."""
        if not self.checkpoint_bin.is_file():
            raise ResumeError(f"{self.path}: no checkpoint.bin (the run stopped before its first checkpoint; "
                              "start it again)")
        candidates = self._candidates()
        if not candidates:
            raise ResumeError(f"{self.path}: no readable checkpoint.json")
        errors = []
        for d in candidates:
            try:
                world = World.from_checkpoint(str(self.checkpoint_bin), list(shapes_for(d)))
            except BadCheckpointError as exc:
                errors.append(str(exc))
                continue
            if int(world.step_count) == int(d["step"]):
                world.set_threads(threads)
                return world, RunState.from_dict(d["state"]), str(d["bodies"])
            errors.append(f"checkpoint.bin is at step {world.step_count}, checkpoint.json at {d['step']}")
        raise ResumeError(f"{self.path}: checkpoint.bin and checkpoint.json do not match ({'; '.join(errors)})")


class _Terminated(BaseException):
    """SIGTERM turned into an exception at a safe point of the Python loop (the engine steps a chunk
    with the GIL released; the handler runs when the chunk returns)."""


class _Progress:
    """A live bar (ETA, particle-steps/s) on a terminal, else one line every ``every_s`` of wall time."""

    LINE_EVERY_S = 30.0

    def __init__(self, show: bool, label: str, total: int, n_particles: int):
        self.live = show and sys.stderr.isatty()
        self.lines = show and not self.live
        self.label, self.total, self.n = label, max(int(total), 1), max(int(n_particles), 1)
        self.done = 0
        self._start = self._last_line = time.monotonic()
        self._bar = None
        if self.live:
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

            from rich.console import Console

            self._bar = Progress(TextColumn("{task.description}"), BarColumn(),
                                 TextColumn("{task.percentage:>5.1f}%"), TimeElapsedColumn(), TextColumn("ETA"),
                                 TimeRemainingColumn(), TextColumn("{task.fields[rate]}"),
                                 console=Console(stderr=True), transient=False)
            self._task = self._bar.add_task(label, total=self.total, rate="")

    def __enter__(self) -> "_Progress":
        if self._bar is not None:
            self._bar.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.__exit__(*exc)

    def advance(self, k: int, wall_s: float) -> None:
        self.done += k
        rate = self.n * k / wall_s if wall_s > 0 else 0.0
        if self._bar is not None:
            self._bar.update(self._task, advance=k, rate=f"{rate / 1e6:.2f} M particle-steps/s")
        elif self.lines and time.monotonic() - self._last_line >= self.LINE_EVERY_S:
            self._last_line = time.monotonic()
            frac = min(self.done / self.total, 1.0)
            # from the wall clock since the start, which also sees what runs between the engine's steps
            # (force rows, the window's updates, snapshots, checkpoints); the engine's time alone is less
            elapsed = time.monotonic() - self._start
            eta = elapsed * (1.0 - frac) / frac if frac > 0 else float("nan")
            print(f"{self.label}: {100 * frac:5.1f} % ({self.done}/{self.total} steps), {rate / 1e6:.2f} M "
                  f"particle-steps/s in the engine, ETA {eta:.0f} s (at most: a stage may end before its "
                  "last step)", file=sys.stderr, flush=True)


class Runner:
    """Steps a world through named stages with exact-resume boundaries (see the module notes).

    ``run_stage(n_max, chunk, on_boundary)`` advances the current stage to at most ``n_max`` steps in
    chunks of ``chunk``; after each chunk ``on_boundary(done)`` gets the steps done in the stage and
    returns ``(stop, updates)``: ``updates`` go into the state's data together with ``done`` in one
    replacement. With a ``folder`` the runner writes a checkpoint after the first chunk that ends
    ``checkpoint_every_s`` of wall time after the last one (the clock runs on across stages) and on
    Ctrl-C or SIGTERM; without one (a repose fill, a calibration trial) it only steps.
    """

    def __init__(self, world: World, folder: RunFolder | None, state: RunState, bodies: str = "", *,
                 show: bool = True, checkpoint_every_s: float = 120.0, hint: str = ""):
        self.world = world
        self.folder = folder
        self.state = state
        self.bodies = bodies
        self.show = show
        self.every = checkpoint_every_s
        self.hint = hint
        self.steps = 0  # steps this runner has taken (all stages)
        self.wall_s = 0.0  # wall time spent in the engine
        self._last_save = time.monotonic()

    def save(self) -> None:
        if self.folder is not None:
            self.folder.save(self.world, self.state, self.bodies)
        self._last_save = time.monotonic()

    def _boundary(self, on_boundary, n_max: int) -> bool:
        done = int(self.world.step_count) - self.state.step0
        stop, updates = on_boundary(done)
        finished = bool(stop) or done >= n_max
        self.state = replace(self.state, done=done, finished=finished, data={**self.state.data, **(updates or {})})
        return finished

    def _step(self, k: int) -> float:
        t0 = time.perf_counter()
        self.world.step(k)
        dt = time.perf_counter() - t0
        self.steps += k
        self.wall_s += dt
        return dt

    def run_stage(self, n_max: int, chunk: int, on_boundary: Callable[[int], tuple[bool, Mapping[str, Any] | None]],
                  label: str) -> None:
        st = self.state
        if st.finished:
            return
        n_max, chunk = int(n_max), max(1, int(chunk))
        if n_max <= st.done:
            self.state = replace(st, finished=True)
            return
        behind = int(self.world.step_count) - st.step0 - st.done
        if behind < 0:
            raise ResumeError(f"state of stage {st.stage!r} is ahead of the world ({-behind} steps)")
        with _terminate_as_exception():
            try:
                if behind > 0:  # resumed from a checkpoint written within a chunk: step to the next boundary
                    k = min(st.done + chunk, n_max) - st.done - behind
                    if k > 0:
                        self._step(k)
                    if self._boundary(on_boundary, n_max):
                        return
                self._chunks(n_max, chunk, on_boundary, label)
            except (KeyboardInterrupt, _Terminated) as exc:
                self.save()
                what = "terminated (SIGTERM)" if isinstance(exc, _Terminated) else "interrupted"
                saved = "; checkpoint written" if self.folder is not None else ""
                raise Interrupted(f"{what} at t = {self.world.time:.6g} s{saved}. {self.hint}".rstrip()) from None
        if self.state.done >= n_max and not self.state.finished:
            self.state = replace(self.state, finished=True)

    def _chunks(self, n_max: int, chunk: int, on_boundary, label: str) -> None:
        remaining = n_max - self.state.done
        with _Progress(self.show, label, remaining, self.world.n_particles) as bar:
            while not self.state.finished and self.state.done < n_max:
                k = min(chunk, n_max - self.state.done)
                bar.n = max(int(self.world.n_particles) - int(self.world.n_frozen), 1)  # computed ones
                bar.advance(k, self._step(k))
                stop = self._boundary(on_boundary, n_max)
                if self.folder is not None and time.monotonic() - self._last_save >= self.every:
                    self.save()  # the wall clock decides when, never what
                if stop:
                    break

    def next_stage(self, stage: str, **updates: Any) -> None:
        self.state = self.state.next(stage, int(self.world.step_count), **updates)


class _terminate_as_exception:
    """Within the block, SIGTERM raises :class:`_Terminated` (main thread only; elsewhere a no-op)."""

    def __enter__(self):
        self._old = None
        try:
            self._old = signal.signal(signal.SIGTERM, self._handler)
        except ValueError:  # not the main thread: leave signals alone
            self._old = None
        return self

    @staticmethod
    def _handler(signum, frame):
        raise _Terminated()

    def __exit__(self, *exc):
        if self._old is not None:
            signal.signal(signal.SIGTERM, self._old)
        return False
