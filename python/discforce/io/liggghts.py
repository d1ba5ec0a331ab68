"""LIGGGHTS 3.8 files: the contact-model mapping, the deck of a disc run, the bed's data file, and the
readers of what LIGGGHTS writes back (force table, atom dumps, log).

Written by hand because no library writes LIGGGHTS decks; the formats are the ones LIGGGHTS-PUBLIC 3.8.0
reads (``read_data`` of ``atom_style granular``, ASCII STL through ``fix mesh/surface/stress``) and
writes (``fix ave/time`` files, ``dump custom``).

Contact model mapping (our engine -> ``pair_style gran model edinburgh/stiffness tangential history
cohesion sjkr rolling_friction cdt fixKc on limitForce on``), per LIGGGHTS atom-type pair:

==============================  ==============================================  ====================
ours                            LIGGGHTS                                        exact?
==============================  ==============================================  ====================
K1 = 5 r_eq min(Y_a, Y_b)       ``LoadingStiffness`` = 5 r_eq min(Y) per type   yes: one soil type per
  (Walton-Braun, eqs. 21-25)      pair, ``overlapExponent`` 1, no adhesion        radius class
K2 = K1 / e^2                   ``UnloadingStiffness`` = 1 / e^2                yes
F_c = xi pi a^2 (eq. 35)        ``cohesion sjkr``, ``cohesionEnergyDensity`` xi  yes (exact areas)
normal damping n_c (eq. 27)     dashpot sqrt(4 m K1 / (1 + (pi / ln e_d)^2)):    yes (e_d chosen so)
                                  ``coefficientRestitution`` e_d
tangential spring n_k K1        k_t = K1 (n_k fixed at 1)                       only n_k = 1
tangential damping (eq. 28)     uses e_d as well                                only when n_c = 1
Coulomb cap mu F_n^s            mu x (total normal force, cohesion included)    no
rolling M = mu_r F_n^s r_con    ``cdt``: mu_r' F_n r_eq along the relative      mono sizes: the
  along the particle's spin       spin; mu_r' = mu_r (r_a + r_b) / 2 / r_eq       torque's size
==============================  ==============================================  ====================

``limitForce on`` clips the spring-plus-damping normal force at zero, as our spring is (with damping,
ours lets the sum go negative while a contact separates). The damping restitution e_d follows from
n_c 2 beta(e) = 2 beta(e_d), beta(e) = 1 / sqrt(1 + (pi / ln e)^2): n_c = 0 gives e_d = 1 (no dashpot;
LIGGGHTS then has no tangential damping either), n_c = 1 gives e_d = e.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from discforce.config.constants import G
from discforce.config.dem import ContactParams
from discforce.errors import ConfigError

__all__ = [
    "TypeTable", "type_table", "damping_restitution", "write_data", "write_stl", "DiscDeck", "write_deck",
    "read_ave_time", "read_dump", "read_log_value", "liggghts_version", "DECK_NAME", "DATA_NAME", "STL_NAME",
    "FORCES_NAME",
]

DECK_NAME = "in.discforce"
DATA_NAME = "bed.data"
STL_NAME = "disc.stl"
FORCES_NAME = "disc_forces.txt"
INITIAL_DUMP = "initial.dump"
FINAL_DUMP = "final.dump"


def damping_restitution(n_c: float, e: float) -> float:
    """e_d with 2 beta(e_d) = n_c 2 beta(e), beta(e) = 1 / sqrt(1 + (pi / ln e)^2) (module notes).

    n_c beta(e) must stay below 1 (a dashpot beyond critical has no restitution to express it)."""
    if n_c <= 0.0:
        return 1.0
    beta = 1.0 / math.sqrt(1.0 + (math.pi / math.log(e)) ** 2) if e < 1.0 else 0.0
    s = n_c * beta
    if s <= 0.0:
        return 1.0
    if s >= 1.0:
        raise ConfigError("damping_factor", n_c, f"n_c beta(e) = {s:.3g} >= 1 cannot be written as a LIGGGHTS "
                          "restitution")
    return math.exp(-math.pi / math.sqrt(1.0 / (s * s) - 1.0))


@dataclass(frozen=True)
class TypeTable:
    """LIGGGHTS atom types: 1..n the soil radius classes, n + 1 steel; per type pair, each property."""

    radii: tuple[float, ...]  # radius of soil type k + 1
    loading_stiffness: np.ndarray  # K1 (N/m), (n+1, n+1)
    unloading_ratio: np.ndarray
    restitution: np.ndarray  # e_d of the dashpot
    friction: np.ndarray
    rolling_friction: np.ndarray
    cohesion: np.ndarray  # xi (J/m^3)
    youngs: tuple[float, ...]  # per type, for LIGGGHTS' time-step check only
    poisson: tuple[float, ...]

    @property
    def n_types(self) -> int:
        return len(self.radii) + 1

    @property
    def steel(self) -> int:
        return self.n_types

    def soil_type(self, radius: np.ndarray) -> np.ndarray:
        """LIGGGHTS type (1-based) of each soil particle from its radius."""
        r = np.asarray(radius, dtype=float)
        classes = np.asarray(self.radii)
        k = np.argmin(np.abs(r[:, None] - classes[None, :]), axis=1)
        if not np.allclose(classes[k], r, rtol=1e-9, atol=0.0):
            raise ValueError("a particle radius is not one of the PSD's classes")
        return k + 1


def type_table(contact: ContactParams, radii: Sequence[float]) -> TypeTable:
    """The per-type-pair LIGGGHTS properties of our contact law (module notes) for these radius classes."""
    for name, pair in (("soil_soil", contact.soil_soil), ("soil_steel", contact.soil_steel)):
        if abs(pair.stiffness_factor - 1.0) > 1e-12:
            raise ConfigError(f"contact.{name}.stiffness_factor", pair.stiffness_factor,
                              "LIGGGHTS' edinburgh/stiffness model fixes n_k = 1")
    rs = tuple(sorted(float(r) for r in set(radii)))
    n = len(rs) + 1
    y_soil, y_steel = contact.soil.yield_strength, contact.steel.yield_strength
    shape = (n, n)
    K1, K2r, ed, mu, mur, xi = (np.zeros(shape) for _ in range(6))
    ss, st = contact.soil_soil, contact.soil_steel
    # steel-steel never touches; its entries only complete the matrices
    K1[-1, -1], K2r[-1, -1], ed[-1, -1] = 5.0 * 1.0 * y_steel, 1.0 / 0.25, 0.5
    mu[-1, -1] = 0.2
    for i, ri in enumerate(rs):
        for j, rj in enumerate(rs):
            req = ri * rj / (ri + rj)
            K1[i, j] = 5.0 * req * min(y_soil, y_soil)
            K2r[i, j] = 1.0 / ss.restitution ** 2
            ed[i, j] = damping_restitution(ss.damping_factor, ss.restitution)
            mu[i, j] = ss.friction
            mur[i, j] = ss.rolling_friction * 0.5 * (ri + rj) / req
            xi[i, j] = ss.cohesion_energy_density
        for a, b in ((i, n - 1), (n - 1, i)):  # sphere-wall: r_eq = r
            K1[a, b] = 5.0 * ri * min(y_soil, y_steel)
            K2r[a, b] = 1.0 / st.restitution ** 2
            ed[a, b] = damping_restitution(st.damping_factor, st.restitution)
            mu[a, b] = st.friction
            mur[a, b] = st.rolling_friction
            xi[a, b] = st.cohesion_energy_density

    def youngs(m):
        return 2.0 * m.shear_modulus * (1.0 + m.poisson)

    return TypeTable(rs, K1, K2r, ed, mu, mur, xi,
                     tuple([youngs(contact.soil)] * len(rs) + [youngs(contact.steel)]),
                     tuple([contact.soil.poisson] * len(rs) + [contact.steel.poisson]))


def _num(x: float) -> str:
    return repr(float(x))


def write_data(path: str | Path, ids: np.ndarray, types: np.ndarray, radii: np.ndarray, density: float,
               positions: np.ndarray, box: tuple[Sequence[float], Sequence[float]], n_types: int,
               velocities: np.ndarray | None = None, omegas: np.ndarray | None = None) -> Path:
    """A ``read_data`` file of ``atom_style granular``: ``id type diameter density x y z`` per atom, and a
    Velocities section (``id vx vy vz wx wy wz``) when velocities are given. Full round-trip precision."""
    path = Path(path)
    n = len(ids)
    lo, hi = box
    lines = [f"LIGGGHTS data file: {n} soil particles (written by discforce)", "",
             f"{n} atoms", f"{n_types} atom types", "",
             f"{_num(lo[0])} {_num(hi[0])} xlo xhi", f"{_num(lo[1])} {_num(hi[1])} ylo yhi",
             f"{_num(lo[2])} {_num(hi[2])} zlo zhi", "", "Atoms", ""]
    for k in range(n):
        x, y, z = positions[k]
        lines.append(f"{int(ids[k])} {int(types[k])} {_num(2.0 * radii[k])} {_num(density)} "
                     f"{_num(x)} {_num(y)} {_num(z)}")
    if velocities is not None:
        w = omegas if omegas is not None else np.zeros_like(velocities)
        lines += ["", "Velocities", ""]
        for k in range(n):
            lines.append(f"{int(ids[k])} " + " ".join(_num(v) for v in (*velocities[k], *w[k])))
    path.write_text("\n".join(lines) + "\n")
    return path


def write_stl(path: str | Path, vertices: np.ndarray, triangles: np.ndarray) -> Path:
    """An ASCII STL of a triangle mesh (trimesh writes it; LIGGGHTS reads ASCII STL)."""
    import trimesh

    mesh = trimesh.Trimesh(np.asarray(vertices, dtype=float), np.asarray(triangles, dtype=np.int64),
                           process=False)
    Path(path).write_text(trimesh.exchange.stl.export_stl_ascii(mesh))
    return Path(path)


@dataclass(frozen=True)
class DiscDeck:
    """What a disc-run deck needs (SI; the STL is written at the disc's start pose)."""

    table: TypeTable
    time_step: float
    bin_length: float
    bin_width: float
    bin_depth: float
    relax_steps: int
    top_layer_z: float  # particles with centres above this, in the central region, measure the rise
    central_x: tuple[float, float]
    central_y: tuple[float, float]
    disc_centre: tuple[float, float, float]  # at the start, before the relaxation's rise is added
    axle: tuple[float, float, float]
    speed: float
    omega: float  # rad/s about the axle
    run_steps: int
    log_every: int
    skin: float
    gravity: float = G
    header: tuple[str, ...] = field(default_factory=tuple)


def _matrix(name: str, prop: str, m: np.ndarray) -> str:
    n = m.shape[0]
    vals = " ".join(_num(m[i, j]) for i in range(n) for j in range(n))
    return f"fix {name} all property/global {prop} peratomtypepair {n} {vals}"


_WALL = ("wall/gran model edinburgh/stiffness tangential history cohesion sjkr rolling_friction cdt")


def deck_text(d: DiscDeck) -> str:
    """The deck of a disc run (module notes): read the bed, relax it, place the disc, tow it, log."""
    t = d.table
    L, W, D = d.bin_length, d.bin_width, d.bin_depth
    x0, y0, z0 = d.disc_centre
    ax, ay, az = d.axle
    steel = t.steel
    out = [f"# {line}" for line in d.header]
    out += [
        "# Run from this folder: liggghts -in in.discforce   or   mpirun -np N liggghts -in in.discforce",
        "atom_style      granular",
        "atom_modify     map array",
        "boundary        f f f",
        "newton          off",
        "communicate     single vel yes",
        "units           si",
        "processors      * 1 1",
        f"read_data       {DATA_NAME}",
        f"neighbor        {_num(d.skin)} bin",
        "neigh_modify    delay 0",
        "hard_particles  yes",
        "# contact model: the mapping of discforce.io.liggghts (soil types 1.."
        f"{steel - 1} by radius, type {steel} steel)",
        _matrix("m_k1", "LoadingStiffness", t.loading_stiffness),
        _matrix("m_k2", "UnloadingStiffness", t.unloading_ratio),
        _matrix("m_kc", "coefficientAdhesionStiffness", np.zeros_like(t.loading_stiffness)),
        _matrix("m_fo", "pullOffForce", np.zeros_like(t.loading_stiffness)),
        _matrix("m_gs", "surfaceEnergy", np.zeros_like(t.loading_stiffness)),
        "fix m_dex all property/global overlapExponent scalar 1.0",
        "fix m_cex all property/global adhesionExponent scalar 1.0",
        _matrix("m_e", "coefficientRestitution", t.restitution),
        _matrix("m_mu", "coefficientFriction", t.friction),
        _matrix("m_mur", "coefficientRollingFriction", t.rolling_friction),
        _matrix("m_coh", "cohesionEnergyDensity", t.cohesion),
        f"fix m_Y all property/global youngsModulus peratomtype {' '.join(_num(v) for v in t.youngs)}",
        f"fix m_nu all property/global poissonsRatio peratomtype {' '.join(_num(v) for v in t.poisson)}",
        "pair_style gran model edinburgh/stiffness tangential history cohesion sjkr rolling_friction cdt "
        "fixKc on limitForce on",
        "pair_coeff * *",
        f"timestep        {_num(d.time_step)}",
        "# the bin: floor and four walls, steel",
        f"fix wz  all {_WALL} primitive type {steel} zplane {_num(-D)} fixKc on limitForce on",
        f"fix wx0 all {_WALL} primitive type {steel} xplane 0.0 fixKc on limitForce on",
        f"fix wx1 all {_WALL} primitive type {steel} xplane {_num(L)} fixKc on limitForce on",
        f"fix wy0 all {_WALL} primitive type {steel} yplane 0.0 fixKc on limitForce on",
        f"fix wy1 all {_WALL} primitive type {steel} yplane {_num(W)} fixKc on limitForce on",
        f"fix gravi all gravity {_num(d.gravity)} vector 0.0 0.0 -1.0",
        "fix integr all nve/sphere",
        "thermo_style    custom step atoms ke cpu",
        "thermo          1000",
        "thermo_modify   lost ignore norm no",
        "# relaxation: a data file carries no contact history (plastic overlaps), so every contact starts",
        "# on the loading branch; the bed settles onto it before the disc enters. The surface's rise is",
        "# the rise of the mean centre height of the top layer, and the disc is raised by as much.",
        f"region rtop block {_num(d.central_x[0])} {_num(d.central_x[1])} {_num(d.central_y[0])} "
        f"{_num(d.central_y[1])} {_num(d.top_layer_z)} INF units box",
        "group top region rtop",
        "variable ztop equal xcm(top,z)",
        "run 0",
        "variable z_before equal ${ztop}",
        f"run {int(d.relax_steps)}",
        "variable z_after equal ${ztop}",
        "variable rise equal ${z_after}-${z_before}",
        f"variable zc equal {_num(z0)}+${{rise}}",
        "print \"DISCFORCE rise ${rise}\"",
        "# the disc (type steel), towed along +x and spun about its axle",
        "reset_timestep 0",
        f"fix disc all mesh/surface/stress file {STL_NAME} type {steel} move 0.0 0.0 ${{rise}} "
        f"reference_point {_num(x0)} {_num(y0)} ${{zc}}",
        f"fix wdisc all {_WALL} mesh n_meshes 1 meshes disc fixKc on limitForce on",
        f"fix mvlin all move/mesh mesh disc linear {_num(d.speed)} 0.0 0.0",
    ]
    if d.omega != 0.0:
        period = 2.0 * math.pi / abs(d.omega)
        s = 1.0 if d.omega > 0 else -1.0
        out.append(f"fix mvrot all move/mesh mesh disc rotate origin {_num(x0)} {_num(y0)} ${{zc}} axis "
                   f"{_num(s * ax)} {_num(s * ay)} {_num(s * az)} period {_num(period)}")
    out += [
        "variable tt equal step*dt",
        "variable Fx equal f_disc[1]",
        "variable Fy equal f_disc[2]",
        "variable Fz equal f_disc[3]",
        "variable Tx equal f_disc[4]",
        "variable Ty equal f_disc[5]",
        "variable Tz equal f_disc[6]",
        f"dump d0 all custom 1 {INITIAL_DUMP} id type radius x y z",
        "run 0",
        "undump d0",
        f"fix fout all ave/time 1 1 {int(d.log_every)} v_tt v_Fx v_Fy v_Fz v_Tx v_Ty v_Tz file {FORCES_NAME}",
        "thermo_style    custom step atoms ke v_Fx v_Fy v_Fz cpu",
        f"run {int(d.run_steps)}",
        f"dump d1 all custom 1 {FINAL_DUMP} id type radius x y z vx vy vz",
        "run 0",
        "print \"DISCFORCE done\"",
    ]
    return "\n".join(out) + "\n"


def write_deck(path: str | Path, deck: DiscDeck) -> Path:
    Path(path).write_text(deck_text(deck))
    return Path(path)


def read_ave_time(path: str | Path) -> tuple[list[str], np.ndarray]:
    """A ``fix ave/time`` file: (column names, rows). The names come from its second comment line."""
    names: list[str] = []
    rows = []
    for line in Path(path).read_text().splitlines():
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            words = s[1:].split()
            if words and words[0] == "TimeStep":
                names = words
            continue
        rows.append([float(v) for v in s.split()])
    return names, np.array(rows, dtype=float).reshape(len(rows), len(names) if names else -1)


def read_dump(path: str | Path) -> dict[str, np.ndarray]:
    """The last snapshot of a ``dump custom`` file, one array per column, sorted by atom id."""
    lines = Path(path).read_text().splitlines()
    starts = [k for k, s in enumerate(lines) if s.startswith("ITEM: TIMESTEP")]
    if not starts:
        raise ValueError(f"{path}: not a LIGGGHTS dump")
    block = lines[starts[-1]:]
    k = next(i for i, s in enumerate(block) if s.startswith("ITEM: NUMBER OF ATOMS"))
    n = int(block[k + 1])
    a = next(i for i, s in enumerate(block) if s.startswith("ITEM: ATOMS"))
    cols = block[a].split()[2:]
    data = np.array([[float(v) for v in s.split()] for s in block[a + 1:a + 1 + n]], dtype=float)
    data = data.reshape(n, len(cols))
    order = np.argsort(data[:, cols.index("id")]) if "id" in cols else np.arange(n)
    return {c: data[order, i] for i, c in enumerate(cols)}


def read_log_value(path: str | Path, key: str) -> float | None:
    """The number after ``DISCFORCE <key>`` printed by the deck, or None."""
    m = re.findall(rf"^DISCFORCE {re.escape(key)} (\S+)", Path(path).read_text(), flags=re.M)
    return float(m[-1]) if m else None


def liggghts_version(log_text: str) -> str | None:
    """The version line LIGGGHTS prints first, e.g. 'LIGGGHTS-PUBLIC 3.8.0, compiled ...'."""
    m = re.search(r"LIGGGHTS \(Version ([^)]*)\)", log_text)
    return m.group(1).strip() if m else None
