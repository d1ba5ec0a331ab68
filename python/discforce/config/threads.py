"""Worker threads of this process: $DISCFORCE_THREADS (the CLI's --threads), else the caller's, else all cores.

The DEM engine's step and the analytical model's blocks of settings read it; neither's results depend
on it (both are deterministic for any thread count).
"""

from __future__ import annotations

import os

from discforce.errors import ConfigError

THREADS_ENV = "DISCFORCE_THREADS"  # worker threads for every run of this process (the CLI's --threads)


def threads_for(requested: int | None) -> int:
    """Worker threads: $DISCFORCE_THREADS (set by ``--threads``), else ``requested`` (a config's), else
    all cores. Raises ConfigError naming the variable when it is not a whole number in 1-4096."""
    env = os.environ.get(THREADS_ENV, "").strip()
    if env:
        try:
            n = int(env)
        except ValueError:
            n = 0
        if not 1 <= n <= 4096:
            raise ConfigError(THREADS_ENV, env, "allowed range 1 <= threads <= 4096 (a whole number)")
        return n
    return int(requested) if requested else max(1, os.cpu_count() or 1)
