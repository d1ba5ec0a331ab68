"""Constants with one home: gravity, the engine's material ids, and the defaults of the post-processing
choices (steady-state window, heap-angle fit). Table 2's material and contact defaults live beside their
fields in :mod:`discforce.config.dem`, each with its source.
"""

from __future__ import annotations

G = 9.81  # m/s^2, standard gravity (rounded as in the DEM decks of shared/peers and the analytical model)
GRAVITY = (0.0, 0.0, -G)  # m/s^2, the DEM's gravity vector (z up)

SOIL, STEEL = 0, 1  # material ids of the DEM engine

# steady-state window of a force record (discforce.dem.post.steady_state)
DEFAULT_N_BLOCKS = 40  # blocks over the engaged record (choice)
DEFAULT_MIN_FRACTION = 0.4  # shortest window, fraction of the engaged record (choice)
DEFAULT_MIN_BLOCKS = 8  # shortest window in blocks, so the slope test has a few degrees of freedom
DEFAULT_ALPHA = 0.01  # significance level of the band and trend tests (choice)
DEFAULT_REL_TOL = 0.0  # relative band always accepted, whatever the noise (choice: none)
DEFAULT_GUARD_BLOCKS = 1  # blocks dropped at each end of the accepted run (choice)

# heap-angle fit of the angle of repose (discforce.dem.post.heap_angle)
DEFAULT_N_SECTORS = 8  # azimuthal sectors (choice)
DEFAULT_R_MIN_FRACTION = 0.2  # inner fit limit / tray radius: excludes the heap's rounded top (choice)
DEFAULT_R_MAX_FRACTION = 0.9  # outer fit limit / tray radius: excludes the roll-over at the rim (choice)
DEFAULT_MIN_POINTS = 4  # fewest profile points for a sector's fit

# Noise floor of a force (choice): below it a ratio of two forces means nothing. The paper's load cells
# have a 5 kN capacity (Khosravani et al. 2023, section 2.1); 0.1 % of it, 5 N, is taken as what a
# measurement resolves. A model's round-off (1e-13 N for a force that is zero by symmetry) lies far below.
# A stated tilt effect is compared only where the force at both tilts is above it ("not comparable" else).
FORCE_NOISE_FLOOR_N = 5.0
