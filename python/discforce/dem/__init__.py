"""The DEM: the public API (what users, the command line, calibration and studies import).

The compiled engine (:class:`World`, :class:`Shape`, its named errors) comes from the private
extension ``discforce._core``; everything else is the scenarios, their runner and their results::

    from discforce import dem

    summary = dem.start("examples/paper/quick/sweep45-tilt0.toml", "runs/q45")   # any scenario kind
    summary = dem.resume("runs/q45")                                              # after a stop
    s = dem.load_disc_run_summary("runs/q45")                                     # typed summary.json
    result = dem.run_repose(dem.load_scenario("examples/repose/quick.toml"))      # angle of repose
    s = dem.run_shear(dem.load_scenario("examples/lab/shear.toml"), "runs/shear")  # laboratory tests
    s.cohesion_Pa, s.cohesion_ci_Pa                                               # typed: dem.ShearSummary
"""

from discforce.config.dem import (
    BedConfig,
    ContactParams,
    DiscRunConfig,
    ReposeConfig,
    load_scenario,
    scenario_from_dict,
)
from discforce.dem.engine import (
    BadCheckpointError,
    DemError,
    InvalidInputError,
    NonFiniteStateError,
    OutOfDomainError,
    RunawayParticleError,
    Shape,
    UnstableTimeStepError,
    World,
    build_world,
    engine_version,
)
from discforce.dem.runner import Interrupted, ResumeError, RunFolder
from discforce.dem.scenarios import Scenario, kinds, resume, scenario, start
from discforce.dem.scenarios.repose import FillResult, ReposeResult, quick_config, run_repose
from discforce.config.lab import CompressionConfig, ConeConfig, ShearConfig
from discforce.dem.scenarios.lab_compress import run_compression
from discforce.dem.scenarios.lab_cone import run_cone
from discforce.dem.scenarios.lab_shear import run_shear
from discforce.dem.summary import (
    CompressionSummary,
    ConeSummary,
    DiscRunSummary,
    RunBed,
    RunSetting,
    ShearSummary,
    load_disc_run_summary,
    load_lab_summary,
    load_run_bed,
    summary_json,
)

__all__ = [
    "BedConfig", "ContactParams", "DiscRunConfig", "ReposeConfig", "load_scenario", "scenario_from_dict",
    "BadCheckpointError", "DemError", "InvalidInputError", "NonFiniteStateError", "OutOfDomainError",
    "RunawayParticleError", "Shape", "UnstableTimeStepError", "World", "build_world", "engine_version",
    "Interrupted", "ResumeError", "RunFolder", "Scenario", "kinds", "resume", "scenario", "start",
    "FillResult", "ReposeResult", "quick_config", "run_repose",
    "DiscRunSummary", "RunSetting", "load_disc_run_summary", "RunBed", "load_run_bed",
    "ShearSummary", "CompressionSummary", "ConeSummary", "load_lab_summary", "summary_json",
    "ShearConfig", "CompressionConfig", "ConeConfig", "run_shear", "run_compression", "run_cone",
]
