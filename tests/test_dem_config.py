"""DEM scenario configs: unknown keys, units, ranges, Table 2 defaults, documented defaults."""

import inspect
import math
import re
import tomllib

import numpy as np
import pytest
from pydantic import BaseModel
from pydantic_core import PydanticUndefined

import discforce.config.dem as cfg
from discforce.config.disc import Disc
from discforce.config.dem import (
    BedConfig,
    ContactParams,
    DiscRunConfig,
    FreeRotation,
    ReposeConfig,
    disc_axle_inertia,
    disc_mass,
    load_scenario,
    scenario_from_dict,
)
from discforce.errors import ConfigError
from discforce.config.schema import validate


def err(model, data):
    with pytest.raises(ConfigError) as e:
        validate(model, data)
    return e.value


# ---------------------------------------------------------------- unknown keys and units


def test_unknown_keys_rejected_with_field_named():
    assert err(BedConfig, {"bin_lenght": 4.0}).field == "bin_lenght"
    e = err(BedConfig, {"contact": {"soil": {"densty": 2600}}})
    assert e.field == "contact.soil.densty" and "unknown key" in str(e)
    assert err(DiscRunConfig, {"rotation": {"mode": "free", "bearing": 1}}).field == "rotation.free.bearing"
    assert err(ReposeConfig, {"fit": {"sectors": 8}}).field == "fit.sectors"


def test_a_table_without_its_tag_takes_the_default_kind():
    """rotation and psd tables name their kind by mode / kind, each defaulted in its first model
    (prescribed, mono): leaving the key out must give that model, not pydantic's 'Unable to extract
    tag', and an unknown tag names the allowed ones."""
    r = validate(DiscRunConfig, {"rotation": {"rpm": 20.0}}).rotation
    assert r.mode == "prescribed" and r.rpm == 20.0
    assert validate(BedConfig, {"psd": {"radius": "15 mm"}}).psd.radius == pytest.approx(0.015)
    e = err(DiscRunConfig, {"rotation": {"mode": "fre"}})
    assert e.field == "rotation" and "allowed prescribed, free" in str(e)
    e = err(BedConfig, {"psd": {"kind": "tab", "radius": "15 mm"}})
    assert e.field == "psd" and "allowed mono, table" in str(e)
    # a key of the other kind is still refused under the defaulted one
    assert err(DiscRunConfig, {"rotation": {"bearing_torque": 1.0}}).field == "rotation.prescribed.bearing_torque"


def test_unit_strings():
    d = validate(DiscRunConfig, {"depth": "67 mm", "speed": "2 km/h", "sweep": "0.7853981633974483 rad",
                                 "log_interval": "2 ms", "checkpoint_wall_interval": "300 s"})
    assert d.depth == pytest.approx(0.067) and d.speed == pytest.approx(2 / 3.6)
    assert d.sweep == pytest.approx(math.pi / 4) and d.log_interval == pytest.approx(0.002)
    assert d.rotation.rpm == pytest.approx(18.45)  # Table 4, sweep 45, tilt 0
    b = validate(BedConfig, {"bin_length": "1 m", "bulk_density": "1.8 g/cm^3", "time_step": "0.01 ms",
                             "contact": {"soil_soil": {"cohesion_energy_density": "9 kPa"}},
                             "psd": {"kind": "table", "classes": [["12 mm", 0.25], ["8 mm", 0.75]]}})
    assert b.bin_length == 1.0 and b.bulk_density == pytest.approx(1800.0)
    assert b.time_step == pytest.approx(1e-5)
    assert b.contact.soil_soil.cohesion_energy_density == pytest.approx(9000.0)
    assert b.psd.radii == pytest.approx((0.008, 0.012))  # sorted
    r = validate(ReposeConfig, {"lift_speed": "0.5 m/s", "tray_height": "2.25 cm", "target_angle": 29})
    assert r.lift_speed == pytest.approx(0.5) and r.tray_height == pytest.approx(0.0225)
    assert r.target_angle == pytest.approx(math.radians(29.0))
    assert err(DiscRunConfig, {"depth": "67 km/h"}).field == "depth"


# ---------------------------------------------------------------- ranges


@pytest.mark.parametrize("data, field", [
    ({"depth": "-5 mm"}, "depth"),
    ({"depth": 0.0}, "depth"),
    ({"depth": "300 mm"}, "depth"),  # deeper than the disc's radius
    ({"sweep": 0}, "sweep"),
    ({"sweep": 95}, "sweep"),
    ({"tilt": 60}, "tilt"),
    ({"speed": "-2 km/h"}, "speed"),
    ({"bed": {"bulk_density": "2700 kg/m^3"}}, "bed.bulk_density"),
    ({"rotation": {"mode": "prescribed", "rpm": -1}}, "rotation.prescribed.rpm"),
    ({"sweep": 30}, "rotation"),  # not a Table 4 setting and no rpm given
    ({"log_interval": "-1 ms"}, "log_interval"),
    ({"threads": 0}, "threads"),
])
def test_disc_run_out_of_range(data, field):
    e = err(DiscRunConfig, data)
    assert e.field == field


@pytest.mark.parametrize("data, field", [
    ({"bulk_density": 2600.0}, "bulk_density"),  # equal to the solid density
    ({"bulk_density": "2.7 g/cm^3"}, "bulk_density"),
    ({"contact": {"soil": {"density": 1500}}}, "bulk_density"),  # now below the default 1860
    ({"contact": {"soil_soil": {"restitution": 0}}}, "contact.soil_soil.restitution"),
    ({"contact": {"soil": {"poisson": 0.5}}}, "contact.soil.poisson"),
    ({"bin_depth": "-1 mm"}, "bin_depth"),
    ({"psd": {"kind": "table", "classes": [["8 mm", 0.5], ["9 mm", 0.4]]}}, "psd.table.classes"),
    ({"psd": {"kind": "mono", "radius": "200 mm"}}, "psd"),  # does not fit a 300 mm bin
    ({"psd": {"kind": "lognormal"}}, "psd"),
    ({"seed": -1}, "seed"),
])
def test_bed_out_of_range(data, field):
    e = err(BedConfig, data)
    assert e.field == field
    assert field.split(".")[-1] in str(e)


def test_bulk_density_message_names_solid_density():
    assert "contact.soil.density = 2600" in str(err(BedConfig, {"bulk_density": 2700}))


def test_repose_ranges():
    assert err(ReposeConfig, {"tray_diameter": "90 mm"}).field == "tray_diameter"
    assert err(ReposeConfig, {"fill_height": "400 mm"}).field == "fill_height"
    assert err(ReposeConfig, {"n_fills": 0}).field == "n_fills"
    assert "r_min_fraction" in str(err(ReposeConfig, {"fit": {"r_min_fraction": 0.95}}))


# ---------------------------------------------------------------- scenario loading


def test_load_scenario_by_kind(tmp_path):
    (tmp_path / "bed.toml").write_text('kind = "bed"\nbin_length = "1000 mm"\nseed = 7\n')
    (tmp_path / "run.toml").write_text(
        'kind = "disc-run"\nbed_file = "beds/b1"\nsweep = 45\ntilt = 20\n'
        '[rotation]\nmode = "free"\nbearing_torque = 0.5\n')
    (tmp_path / "repose.toml").write_text('kind = "repose"\nn_fills = 2\n[contact.soil_soil]\n'
                                          'restitution = 0.3\nrolling_friction = 0.3\n')
    bed = load_scenario(tmp_path / "bed.toml")
    assert isinstance(bed, BedConfig) and bed.bin_length == 1.0 and bed.seed == 7
    run = load_scenario(tmp_path / "run.toml")
    assert isinstance(run, DiscRunConfig) and isinstance(run.rotation, FreeRotation)
    assert run.bed_file == str(tmp_path / "beds" / "b1")  # relative to the config file
    rep = load_scenario(tmp_path / "repose.toml")
    assert isinstance(rep, ReposeConfig) and (rep.e, rep.mu_r) == (0.3, 0.3)

    (tmp_path / "bad.toml").write_text('kind = "bin"\n')
    with pytest.raises(ConfigError) as e:
        load_scenario(tmp_path / "bad.toml")
    assert e.value.field == "kind"
    with pytest.raises(ConfigError) as e:
        scenario_from_dict({"seed": 1})
    assert e.value.field == "kind"
    (tmp_path / "typo.toml").write_text('kind = "repose"\npipe_diametr = "100 mm"\n')
    with pytest.raises(ConfigError) as e:
        load_scenario(tmp_path / "typo.toml")
    assert e.value.field == "pipe_diametr"


def test_disc_run_exclusive_choices():
    assert "bed_file" in str(err(DiscRunConfig, {"bed_file": "b", "bed": {}}))
    assert "disc_stl" in str(err(DiscRunConfig, {"disc_stl": "d.stl", "disc": {}}))
    assert "travel or duration" in str(err(DiscRunConfig, {"travel": 3.0, "duration": 5.0}))
    e = err(DiscRunConfig, {"disc_stl": "d.stl", "rotation": {"mode": "free"}})
    assert e.field == "rotation" and "axle_inertia" in str(e)
    run = validate(DiscRunConfig, {"disc_stl": "d.stl", "rotation": {"mode": "free", "axle_inertia": 0.2}})
    assert run.axle_inertia() == 0.2


def test_prescribed_rpm_from_table4_and_given():
    assert validate(DiscRunConfig, {"sweep": 6, "tilt": 20}).rotation.rpm == pytest.approx(21.98)
    assert validate(DiscRunConfig, {"sweep": 90}).rotation.rpm == 0.0
    run = validate(DiscRunConfig, {"sweep": 30, "rotation": {"mode": "prescribed", "rpm": 20}})
    assert run.rotation.rpm == 20.0 and run.rotation.omega == pytest.approx(20 * 2 * math.pi / 60)


# ---------------------------------------------------------------- physical defaults and derived values


def test_table2_defaults():
    c = ContactParams()
    assert (c.soil.density, c.steel.density) == (2600.0, 7861.0)
    assert (c.soil.shear_modulus, c.steel.shear_modulus) == (5e7, 7.9e10)
    assert (c.soil.poisson, c.steel.poisson) == (0.3, 0.3)
    assert c.soil.yield_strength == 1e7
    ss, st = c.soil_soil, c.soil_steel
    assert (ss.restitution, ss.friction, ss.rolling_friction, ss.cohesion_energy_density) == (0.1, 0.7, 0.28, 9000.0)
    assert (st.friction, st.rolling_friction, st.cohesion_energy_density) == (0.5, 0.05, 3700.0)
    assert (c.soil_soil.damping_factor, c.soil_soil.stiffness_factor) == (0.0, 1.0)
    assert (c.soil_steel.damping_factor, c.soil_steel.stiffness_factor) == (0.0, 1.0)
    b = BedConfig()
    assert (b.bin_length, b.bin_width, b.bin_depth, b.bulk_density) == (4.0, 1.5, 0.3, 1860.0)
    assert b.particle_count == pytest.approx(359188, rel=0.005)  # the paper's count
    d = DiscRunConfig()
    assert (d.depth, d.speed, d.rotation.rpm) == (0.067, pytest.approx(2 / 3.6), 22.6)
    assert d.checkpoint_wall_interval == 120.0
    r = ReposeConfig()
    assert (r.pipe_diameter, r.pipe_length, r.lift_speed) == (0.1, 0.3, 0.5)
    assert (r.tray_diameter, r.tray_height, r.target_angle) == (0.2, 0.0225, pytest.approx(math.radians(29)))


def test_disc_inertia_closed_form_against_quadrature():
    disc = Disc()
    rho = 7861.0
    r, t = disc.radius, disc.thickness
    w = t / math.tan(disc.bevel)
    z = (np.arange(20000) + 0.5) / 20000 * t  # midpoint rule over the thickness
    outer = r - w * z / t
    dz = t / 20000
    assert disc_mass(disc, rho) == pytest.approx(np.sum(math.pi * rho * outer ** 2) * dz, rel=1e-8)
    assert disc_axle_inertia(disc, rho) == pytest.approx(np.sum(0.5 * math.pi * rho * outer ** 4) * dz,
                                                         rel=1e-8)
    flat = Disc(bevel=89.99999)  # -> the flat plate
    assert disc_axle_inertia(flat, rho) == pytest.approx(0.5 * math.pi * rho * r ** 4 * t, rel=1e-6)
    free = validate(DiscRunConfig, {"rotation": {"mode": "free"}})
    assert free.axle_inertia() == pytest.approx(disc_axle_inertia(disc, rho))
    assert 0.15 < free.axle_inertia() < 0.2  # kg m^2: a 7 kg, 460 mm steel disc


# ---------------------------------------------------------------- defaults documented == defaults set


def _config_models():
    # the bases Material and PairParams have required fields; their subclasses give every default
    return [obj for _, obj in inspect.getmembers(cfg, inspect.isclass)
            if issubclass(obj, BaseModel) and obj.__module__ == cfg.__name__
            and obj not in (cfg.Material, cfg.PairParams)]


def test_every_default_is_documented_and_the_docs_give_the_default():
    checked = 0
    for model in _config_models():
        for name, field in model.model_fields.items():
            no_default = field.default is PydanticUndefined and field.default_factory is None
            if no_default or name in ("kind", "mode"):
                continue
            desc = field.description or ""
            default_value = getattr(model(), name)
            section = re.search(r"Default: the defaults of (\w+)\.$", desc)
            if section:  # a nested model: its own fields are checked in its own class
                assert field.default_factory.__name__ == section.group(1)
                assert default_value == field.default_factory()
                checked += 1
                continue
            m = re.search(r"Default: (.*?) \((.+)\)\.$", desc)
            assert m, f"{model.__name__}.{name}: description must state 'Default: ... (source).'"
            text, source = m.group(1), m.group(2)
            assert source.strip(), f"{model.__name__}.{name}: no source"
            if text == "none":
                assert default_value is None, f"{model.__name__}.{name}"
            else:
                parsed = tomllib.loads(f"x = {text}")["x"]
                assert getattr(validate(model, {name: parsed}), name) == default_value, \
                    f"{model.__name__}.{name}: documented {text} != set {default_value!r}"
            checked += 1
    assert checked > 60


def test_defaults_table_covers_nested_sections():
    rows = dict(cfg.defaults_table(DiscRunConfig))
    assert "Default: 1e7" in rows["bed.contact.soil.yield_strength"]
    assert 'Default: "67 mm"' in rows["depth"]
    assert "Table 2" in rows["bed.contact.soil_soil.rolling_friction"]
