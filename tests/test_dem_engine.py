"""The Python face of the compiled engine: arrays in and out, errors as named exceptions, the GIL
released while stepping, progress callbacks, determinism across threads and checkpoints."""

import threading
import time

import numpy as np
import pytest

from discforce.dem import engine
from discforce.config.dem import ContactParams


def small_world(n_side=6, threads=1, seed=3):
    w = engine.build_world(ContactParams(), (-0.2, -0.2, -0.05), (0.2, 0.2, 0.5), threads=threads)
    w.add_body(engine.Shape.container((0.1, 0.1, 0.2), True), (0.0, 0.0, 0.2), (1.0, 0.0, 0.0, 0.0),
               engine.STEEL, {"kind": "fixed"})
    rng = np.random.default_rng(seed)
    g = (np.arange(n_side) - (n_side - 1) / 2) * 0.022
    x, y, z = np.meshgrid(g, g, 0.02 + 0.022 * np.arange(n_side), indexing="ij")
    pos = np.column_stack([x.ravel(), y.ravel(), z.ravel()]) + 1e-3 * (rng.random((x.size, 3)) - 0.5)
    w.add_particles(pos, np.full(len(pos), 0.01), np.zeros(len(pos), dtype=np.uint16))
    return w


def by_id(w, a):
    return a[np.argsort(w.ids())]


def test_arrays_round_trip_and_ids():
    w = small_world()
    assert w.n_particles == 216 and w.positions().shape == (216, 3)
    assert sorted(w.ids()) == list(range(216))
    assert np.all(w.radii() == 0.01) and w.material_ids().dtype == np.uint16


def test_errors_are_named_exceptions(tmp_path):
    w = small_world()
    limit = w.stability_limit()
    with pytest.raises(engine.UnstableTimeStepError, match="stability limit"):
        w.set_time_step(2 * limit)
    with pytest.raises(engine.InvalidInputError, match="positions"):
        w.add_particles(np.array([[np.nan, 0.0, 0.1]]), np.array([0.01]), np.array([0], dtype=np.uint16))
    with pytest.raises(engine.InvalidInputError, match="motion kind"):
        w.set_body_motion(0, {"kind": "teleport"})
    p = tmp_path / "c.bin"
    w.save_checkpoint(str(p))
    data = bytearray(p.read_bytes())
    data[len(data) // 2] ^= 0xFF
    p.write_bytes(bytes(data))
    with pytest.raises(engine.BadCheckpointError):
        w.load_checkpoint(str(p))
    assert issubclass(engine.UnstableTimeStepError, engine.DemError)


def test_progress_callback_and_early_stop():
    w = small_world()
    seen = []
    done = w.step(100, lambda k: seen.append(k) or len(seen) < 3, 10)
    assert seen == [10, 20, 30] and done == 30 and w.step_count == 30


def test_step_releases_the_gil():
    w = small_world(n_side=10)
    ticks = []
    t = threading.Thread(target=lambda: w.step(3000))
    t.start()
    while t.is_alive():  # this loop only runs if the stepping thread has let go of the GIL
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    t.join()
    assert len(ticks) > 5


def test_bitwise_same_for_threads_and_after_restart(tmp_path):
    a, b = small_world(threads=1), small_world(threads=2)
    a.step(400)
    b.step(400)
    assert a.state_hash() == b.state_hash()
    assert np.array_equal(by_id(a, a.positions()), by_id(b, b.positions()))
    c = small_world()
    c.step(200)
    c.save_checkpoint(str(tmp_path / "half.bin"))
    d = engine.World.from_checkpoint(str(tmp_path / "half.bin"), c.shapes())
    d.step(200)
    assert d.state_hash() == a.state_hash()


def test_frozen_periodic_and_checkpoint_shapes_through_the_bindings(tmp_path):
    w = small_world()
    w.step(50)
    z = w.positions()[:, 2]
    mask = z < np.median(z)
    assert w.set_frozen(mask) == mask.sum() == w.n_frozen
    assert np.array_equal(w.frozen(), mask) and np.all(w.velocities()[mask] == 0.0)
    before = w.positions()[mask].copy()
    ids = w.ids()[mask]
    w.step(100)
    order = np.argsort(w.ids())
    assert np.array_equal(w.positions()[order][ids], before), "frozen particles stay put"
    with pytest.raises(engine.InvalidInputError, match="frozen length"):
        w.set_frozen(np.zeros(3, dtype=bool))
    # the checkpoint holds the shapes (and the frozen flags): no shapes needed, given ones checked
    w.save_checkpoint(str(tmp_path / "f.bin"))
    r = engine.World.from_checkpoint(str(tmp_path / "f.bin"))
    assert r.n_frozen == w.n_frozen and r.n_bodies == w.n_bodies
    engine.World.from_checkpoint(str(tmp_path / "f.bin"), w.shapes())
    with pytest.raises(engine.BadCheckpointError, match="another shape"):
        engine.World.from_checkpoint(str(tmp_path / "f.bin"), [engine.Shape.plane((0, 0, 0), (0, 0, 1))])
    r.step(10)
    w.step(10)
    assert r.state_hash() == w.state_hash()
    assert w.freeze_outside((-1.0, -1.0, -1.0), (1.0, 1.0, 1.0), 0.0) == 0
    assert w.periodic == (False, False)
    w.set_periodic(True, False)
    assert w.periodic == (True, False)
