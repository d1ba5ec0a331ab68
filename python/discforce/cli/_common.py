"""What every command module shares: the command collector, console helpers, the error contract.

Each module of this package collects its commands on a :class:`Commands` and :mod:`discforce.cli`
registers them on the one ``app``; no module of the library imports this package.
"""

from __future__ import annotations

import json
import os
import math
from pathlib import Path
from typing import Any, Callable

import typer
from rich.console import Console
from rich.table import Table


class Commands:
    """Commands of one module, registered on a Typer app by :meth:`register` (no import-time side effects)."""

    def __init__(self) -> None:
        self._items: list[tuple[str | None, dict[str, Any], Callable[..., Any]]] = []

    def __call__(self, name: str | None = None, **kwargs: Any) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
        def deco(fn: Callable[..., Any]) -> Callable[..., Any]:
            self._items.append((name, kwargs, fn))
            return fn

        return deco

    def register(self, app: typer.Typer) -> None:
        for name, kwargs, fn in self._items:
            app.command(name, **kwargs)(fn)


def console(err: bool = False) -> Console:
    return Console(stderr=err, highlight=False, soft_wrap=True)


def echo_json(obj: Any) -> None:
    typer.echo(json.dumps(obj, indent=2, default=float))


def num(x: Any, fmt: str = ".2f") -> str:
    """A number for a table; '-' for None or non-finite values."""
    return format(x, fmt) if isinstance(x, (int, float)) and math.isfinite(x) else "-"


def print_pairs(title: str, rows: list[tuple[str, str]]) -> None:
    """A two-column table (name, value) on the terminal."""
    t = Table(title=title)
    t.add_column("quantity")
    t.add_column("value", justify="right")
    for k, v in rows:
        t.add_row(k, v)
    Console().print(t)


def default_out(config: Path) -> Path:
    return Path("dem-runs") / config.stem


def output_folder(path: Path, option: str = "--out") -> Path:
    """Create an output folder for a report; a file in the way or a folder that cannot be made is a
    user mistake (one line, exit 2), not a traceback."""
    from discforce.errors import ConfigError

    if path.exists() and not path.is_dir():
        raise ConfigError(option, str(path), "is a file, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(option, str(path), f"cannot create the folder: {exc.strerror}") from None
    if not os.access(path, os.W_OK):
        raise ConfigError(option, str(path), "is not writable")
    return path


def threads_option():
    return typer.Option(None, "--threads", help="Worker threads (default: the config's, else all cores; the "
                        "results are the same for any number).")


def use_threads(threads: int | None) -> None:
    """Apply --threads to every run of this process (through $DISCFORCE_THREADS, read by the runner)."""
    from discforce.config.threads import THREADS_ENV
    from discforce.errors import ConfigError

    if threads is None:
        return
    if not 1 <= threads <= 4096:
        raise ConfigError("--threads", threads, "allowed range 1 <= threads <= 4096")
    os.environ[THREADS_ENV] = str(threads)
