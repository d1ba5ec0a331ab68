"""Write the paper's eight DEM settings at two scales: examples/paper/{full,quick}/sweep{S}-tilt{T}.toml.

The eight settings are Table 4's (Khosravani et al. 2023): sweep 6, 26, 45, 90 deg x tilt 0, 20 deg, at
67 mm depth and 2 km/h, the disc spinning at Table 4's measured rpm (``rotation.rpm`` left out: the
config reads it from Table 4; ``--rotation free`` lets the disc find its own).

* **full**: the paper's bin, 4000 x 1500 x 300 mm, and every default of the configs (the 9.5 mm spheres
  that make the paper's 359,000 particles at 1860 kg/m^3, Y = 1e7 Pa, time step factor 0.2). The bed is
  made as a periodic 500 x 500 mm tile copied 8 x 3 times; each run travels 1 m with the travelling
  window: a workstation job.
* **quick**: minutes on 2 cores. A bin just wider than the widest footprint (sweep 90: 330 mm across)
  and long enough for a steady window: 750 x 500 x 150 mm; 15 mm spheres (about 2,900 particles);
  Y = 1.16e6 Pa (EDEM's default per Ucgul, Agriculture 2023, 13, 305, quoted in the DEM spec), which
  makes the time step 2.9 times longer than the default's; bed stages shortened (compaction at
  0.3 m/s). The disc stops with its footprint's leading edge 20 mm short of the exit wall, so no soil
  is crushed against it. The same bed in all eight files: prepare it once with
  ``discforce dem bed examples/paper/quick/bed.toml --out DIR`` and give ``--bed DIR`` to the runs.

Run ``python examples/make_paper_configs.py`` after changing a scale here; the files say which scale
they are in their first lines.
"""

from __future__ import annotations

from pathlib import Path

HERE = Path(__file__).resolve().parent
SETTINGS = [(s, t) for s in (6, 26, 45, 90) for t in (0, 20)]

QUICK_BED = {
    "bin_length": '"750 mm"', "bin_width": '"500 mm"', "bin_depth": '"150 mm"',
    "psd": '{ kind = "mono", radius = "15 mm" }', "seed": 1,
}
QUICK_SOIL = {"yield_strength": "1.16e6"}
QUICK_STAGES = {"fill_solid_fraction": 0.3, "settle_time_max": '"1.5 s"', "compact_speed": '"0.3 m/s"',
                "compact_hold_time": '"0.05 s"', "release_speed": '"0.3 m/s"', "relax_time_max": '"0.3 s"'}

FULL_NOTE = """\
# Scale: FULL, the paper's soil bin (Khosravani et al. 2023, section 2.3): 4000 x 1500 x 300 mm, 9.5 mm
# spheres (about 359,000 particles at 1860 kg/m^3), Y = 1e7 Pa (not calibrated), time step factor 0.2,
# 1 ms force rows. The travelling window computes about 20,000 of the particles; 1 m of travel leaves at
# least 0.5 m of engaged travel for the steady state (sweep 6's footprint is the longest, about 0.46 m):
# about 1.3e10 particle-steps, under an hour on 2 cores. Snapshots every 250 ms (each holds every
# particle, about 25 MB).
# Prepare the bed once: discforce dem bed examples/paper/full/bed.toml --out beds/full
# then: discforce dem run THIS_FILE --bed beds/full --out runs/NAME"""

FULL_BED = """\
# The paper's bed: every default of BedConfig but the tile.
# Scale: FULL, the paper's soil bin (Khosravani et al. 2023, section 2.3): 4000 x 1500 x 300 mm, 9.5 mm
# spheres (about 359,000 particles at 1860 kg/m^3), Y = 1e7 Pa (not calibrated: see examples/README.md).
# Made as one periodic tile of 500 x 500 x 300 mm (about 15,000 particles) compacted like a whole bed and
# copied 8 x 3 times with every contact's history, so the bed is seam-free and periodic along x and y (no
# side or end walls). One bed serves all eight settings:
#   discforce dem bed examples/paper/full/bed.toml --out beds/full
# then: discforce dem run examples/paper/full/sweep45-tilt0.toml --bed beds/full --out runs/full-45-0
kind = "bed"

[tile]
nx = 8
ny = 3
"""

QUICK_NOTE = """\
# Scale: QUICK, minutes on 2 cores, not the paper's: a 750 x 500 x 150 mm bin (just wider than the widest
# footprint, 330 mm at sweep 90, and long enough for a steady window) of 15 mm spheres (about 2,900
# particles), Y = 1.16e6 Pa (EDEM's default per Ucgul 2023, quoted in the DEM spec) for a 2.9 times longer
# time step, faster bed stages. The disc stops 20 mm short of the exit wall. Same bed in all eight files:
# discforce dem bed examples/paper/quick/bed.toml --out beds/quick, then --bed beds/quick on each run."""


def _table(name: str, values: dict) -> str:
    return f"[{name}]\n" + "".join(f"{k} = {v}\n" for k, v in values.items())


def _quick_bed_tables(prefix: str) -> str:
    head = _table(prefix.rstrip("."), QUICK_BED) if prefix else "".join(f"{k} = {v}\n" for k, v in QUICK_BED.items())
    return (head + "\n" + _table(f"{prefix}contact.soil", QUICK_SOIL) + "\n" + _table(f"{prefix}stages", QUICK_STAGES))


def quick_travel() -> float:
    """Travel (m) from the default start (footprint's leading edge one largest diameter plus the disc's
    thickness short of the entry wall, as disc_run.plan_run places it) to the leading edge 20 mm short of
    the exit wall: bin length - 20 mm + 30 mm + 6 mm, the same for every setting (the footprint cancels)."""
    return 0.750 - 0.020 + 2 * 0.015 + 0.006


WINDOW = ('[window]\nmode = "auto"  # compute only the soil around the disc (margins: the defaults of '
          'TravellingWindow);\n               # --window off computes every particle\n')


def run_file(scale: str, sweep: int, tilt: int) -> str:
    common = (f'kind = "disc-run"\nsweep = {sweep}\ntilt = {tilt}\ndepth = "67 mm"\nspeed = "2 km/h"\n'
              f'# rotation: Table 4\'s measured rpm for this setting (rotation.rpm left out)\n')
    if scale == "full":
        common = common.replace('speed = "2 km/h"\n', 'speed = "2 km/h"\ntravel = "1.0 m"\nsnapshot_interval = "250 ms"\n')
        return f"# The paper's DEM setting sweep {sweep} deg, tilt {tilt} deg.\n{FULL_NOTE}\n{common}\n{WINDOW}"
    travel = quick_travel()
    return (f"# The paper's DEM setting sweep {sweep} deg, tilt {tilt} deg.\n{QUICK_NOTE}\n{common}"
            f'travel = "{1e3 * travel:.1f} mm"\nlog_interval = "1 ms"\nsnapshot_interval = "100 ms"\n\n'
            '[steady]\nmargin = "100 mm"  # engaged 100 mm (3.3 particle diameters) clear of the bed\'s ends: '
            'soil pushed\n                   # ahead of the disc piles against the exit wall from about 50 mm\n\n'
            + WINDOW + "\n" + _quick_bed_tables("bed."))


def bed_file(scale: str) -> str:
    if scale == "full":
        return FULL_BED
    return f"# The bed of the quick scale.\n{QUICK_NOTE}\nkind = \"bed\"\n" + _quick_bed_tables("")


def main() -> None:
    for scale in ("full", "quick"):
        folder = HERE / "paper" / scale
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "bed.toml").write_text(bed_file(scale))
        for sweep, tilt in SETTINGS:
            (folder / f"sweep{sweep}-tilt{tilt}.toml").write_text(run_file(scale, sweep, tilt))
    print(f"wrote {2 * (len(SETTINGS) + 1)} files under {HERE / 'paper'}")


if __name__ == "__main__":
    main()
