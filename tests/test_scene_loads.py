"""Loads in scene files: the [head] and [load.*] tables, their validation, the drives they mean, sweeps over their
values (nothing rebuilt) and ``nlink run``."""

import dataclasses

import numpy as np
import pytest

import nlink_casadi as nc
from nlink_casadi import signals
from nlink_casadi.cli import main
from nlink_casadi.integrate import integrator_cache
from nlink_casadi.scene import (
    BackgroundFlowLoad,
    FollowerForceLoad,
    HeadTable,
    Loads,
    MagneticFieldLoad,
    Scene,
    SceneError,
    TimeSpan,
    schema,
)


def text(*tables, filament='N = 8\nbase = "free"', time="t_end = 0.01\nn_out = 5", head=None, extra=""):
    """A scene with the given [load.*] tables, each ("name", "body")."""
    out = f'name = "t"\n[filament]\n{filament}\n'
    if head is not None:
        out += f"[head]\n{head}\n"
    out += "".join(f"[load.{name}]\n{body}\n" for name, body in tables)
    return out + f"[time]\n{time}\n" + extra


def error_of(scene_text):
    with pytest.raises(SceneError) as info:
        Scene.from_toml_text(scene_text, source="s.toml")
    return str(info.value)


HEAD = 'radius = 0.05\nviscosity = 1.0\nmoment = [2.0, 0.5]'
HARMONIC_FIELD = 'signal = "harmonic"\nvalue = [1.0, 0.0]\namplitude = [0.0, 0.7]\nsperm_number = 3.0\nphase = 0.2'
PINNED = 'N = 8\nbase = "pinned"'

LOAD_SCENES = {
    "magnetic head": text(("magnetic_field", HARMONIC_FIELD), head=HEAD, time="periods = 1\nn_out = 9"),
    "magnetic tail, formula profile": text(("magnetic_field", 'magnetisation = 2.0\nprofile = "cos(pi*s/L)"\n'
                                                              'value = [0.0, 1.0]')),
    "rotating field": text(("magnetic_field", 'magnetisation = 1.0\nprofile = "first_quarter"\nsignal = "rotating"\n'
                                              'magnitude = 2.0\nomega = 50.0')),
    "sampled field": text(("magnetic_field", 'magnetisation = 1.0\nsignal = "sampled"\nt_samples = [0.0, 0.005, 0.01]'
                                             '\nvalues = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.5]]')),
    "follower": text(("follower_force", 'signal = "harmonic"\nvalue = 20.0\namplitude = 5.0\nomega = 80.0'),
                     filament='N = 8\nbase = "clamped"\nclamp = "joint"'),
    "tip and line forces": text(("tip_force", "value = [0.5, -1.0]"), ("line_force", "value = [0.0, -2.0]"),
                                filament=PINNED),
    "head force": text(("head_force", "value = [-1.0, 0.0]"), head="radius = 0.1\ndrag_par = 1.0\n"
                                                                   "drag_perp = 2.0\nrotational_drag = 0.01"),
    "heave": text(("base_motion", 'signal = "harmonic"\namplitude = [0.0, 0.1]\nsperm_number = 4.0'),
                  filament=PINNED, time="periods = 1\nn_out = 9"),
    "shear": text(("background_flow", 'type = "shear"\nrate = 5.0'), filament=PINNED),
    "extension with velocity": text(("background_flow", 'type = "extension"\nrate = -3.0\nvelocity = [0.1, 0.0]')),
    "general flow": text(("background_flow", 'type = "general"\ngradient = [[0.1, 1.0], [-0.5, -0.1]]')),
    "with actuation": text(("line_force", "value = [0.0, -1.0]"), filament=PINNED, time="periods = 1\nn_out = 9",
                           extra='[actuation]\ntype = "base_torque"\namplitude = 0.5\nsperm_number = 3.0\n'),
}


@pytest.mark.parametrize("name", list(LOAD_SCENES))
def test_load_scenes_round_trip_and_run(name):
    scene = Scene.from_toml_text(LOAD_SCENES[name])
    again = Scene.from_toml_text(scene.to_toml())
    assert again == scene and again.to_toml() == scene.to_toml()
    assert scene.at(6) == scene.with_values({"filament.N": 6})
    traj = scene.simulate()
    assert traj.success, traj.message


def _inputs(name):
    scene = Scene.from_toml_text(LOAD_SCENES[name])
    traj = scene.simulate()
    return scene, traj.t, traj.inputs()


def test_magnetic_tables_mean_the_documented_field_and_moments():
    scene, t, ins = _inputs("magnetic head")
    omega = 3.0**4 / 2.0  # E (Sp / L)^4 / c_perp
    np.testing.assert_allclose(ins["field"], np.column_stack([np.ones_like(t), 0.7 * np.cos(omega * t + 0.2)]),
                               rtol=0, atol=1e-14)
    np.testing.assert_array_equal(ins["head_moment"], np.tile([2.0, 0.5], (len(t), 1)))
    np.testing.assert_array_equal(ins["magnetisation"], 0.0)
    assert scene.filament.head == nc.Head.sphere(0.05, 1.0)
    # a profile formula: link moments h M (1/h) int cos(pi s / L) ds over each link (the exact cell average)
    scene, t, ins = _inputs("magnetic tail, formula profile")
    edges = np.linspace(0.0, 1.0, 9)
    cell = 2.0 * (np.sin(np.pi * edges[1:]) - np.sin(np.pi * edges[:-1])) / np.pi
    np.testing.assert_allclose(ins["magnetisation"], np.tile(cell, (len(t), 1)), rtol=0, atol=1e-14)
    np.testing.assert_array_equal(ins["field"], np.tile([0.0, 1.0], (len(t), 1)))
    # rotating, first quarter: mu_i = h M on the links whose midpoint is in [0, L/4)
    scene, t, ins = _inputs("rotating field")
    np.testing.assert_allclose(ins["field"], 2.0 * np.column_stack([np.cos(50.0 * t), np.sin(50.0 * t)]), rtol=0,
                               atol=1e-14)
    np.testing.assert_array_equal(ins["magnetisation"][0], [0.125, 0.125, 0, 0, 0, 0, 0, 0])
    # sampled: linear interpolation (numpy as reference)
    scene, t, ins = _inputs("sampled field")
    ts, vs = [0.0, 0.005, 0.01], np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.5]])
    for k in range(2):
        np.testing.assert_allclose(ins["field"][:, k], np.interp(t, ts, vs[:, k]), rtol=0, atol=1e-14)


def test_force_motion_and_flow_tables_mean_the_documented_inputs():
    _, t, ins = _inputs("follower")
    np.testing.assert_allclose(ins["follower_force"], 20.0 + 5.0 * np.cos(80.0 * t), rtol=0, atol=1e-13)
    np.testing.assert_array_equal(ins["alpha"], 0.0)  # the clamp holds theta0(0) of the straight shape
    _, t, ins = _inputs("tip and line forces")
    np.testing.assert_array_equal(ins["tip_force"], np.tile([0.5, -1.0], (len(t), 1)))
    np.testing.assert_array_equal(ins["line_force"], np.tile([0.0, -2.0], (len(t), 1)))
    _, t, ins = _inputs("head force")
    np.testing.assert_array_equal(ins["head_force"], np.tile([-1.0, 0.0], (len(t), 1)))
    _, t, ins = _inputs("heave")
    omega = 4.0**4 / 2.0
    np.testing.assert_allclose(ins["base_position"][:, 1], 0.1 * np.cos(omega * t), rtol=0, atol=1e-15)
    np.testing.assert_allclose(ins["base_velocity"][:, 1], -0.1 * omega * np.sin(omega * t), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(ins["base_position"][:, 0], 0.0)
    _, t, ins = _inputs("shear")
    np.testing.assert_array_equal(ins["flow_gradient"], np.tile([0.0, 5.0, 0.0, 0.0], (len(t), 1)))
    _, t, ins = _inputs("extension with velocity")
    np.testing.assert_array_equal(ins["flow_gradient"], np.tile([-3.0, 0.0, 0.0, 3.0], (len(t), 1)))
    np.testing.assert_array_equal(ins["flow_velocity"], np.tile([0.1, 0.0], (len(t), 1)))
    _, t, ins = _inputs("general flow")
    np.testing.assert_array_equal(ins["flow_gradient"], np.tile([0.1, 1.0, -0.5, -0.1], (len(t), 1)))
    _, t, ins = _inputs("with actuation")
    np.testing.assert_allclose(ins["tau"][:, 0], 0.5 * np.cos(3.0**4 / 2.0 * t), rtol=0, atol=1e-14)
    np.testing.assert_array_equal(ins["line_force"], np.tile([0.0, -1.0], (len(t), 1)))


def test_a_scene_runs_like_the_python_factories():
    scene = Scene.from_toml_text(LOAD_SCENES["magnetic head"])
    f = nc.Filament(8, base="free", head=nc.Head.sphere(0.05, 1.0))
    omega = f.omega_for_sperm_number(3.0)
    drive = nc.magnetic_field(f, signals.harmonic([1.0, 0.0], [0.0, 0.7], omega, 0.2), head_moment=[2.0, 0.5])
    assert scene.drive().key == drive.key
    np.testing.assert_array_equal(scene.drive().values, drive.values)
    direct = nc.simulate(f, np.zeros(8), scene.output_times(), drive=drive)
    np.testing.assert_array_equal(scene.simulate().X, direct.X)


def test_sweeps_over_load_values_rebuild_nothing(monkeypatch):
    """A load's amplitude, frequency, magnitude and the magnetisation are drive parameters: new values reuse every
    built integrator (and the output grid in periods keeps its unit-time integrator)."""
    # the automatic JIT switches to the compiled right-hand side once the recorded run time of a model reaches the
    # compile estimate: on a loaded machine that happened inside this loop (a build of 0.41 s), which is not what
    # this test is about
    monkeypatch.setenv("NLINK_CASADI_JIT", "0")
    scene = Scene.from_toml_text(text(("magnetic_field", 'magnetisation = 1.0\n' + HARMONIC_FIELD), head=HEAD,
                                      time="periods = 1\nn_out = 9"))
    first = scene.simulate()
    assert first.success
    keys = {k for k, _ in integrator_cache.items()}
    for values in ({"load.magnetic_field.sperm_number": 2.0}, {"load.magnetic_field.omega": 30.0},
                   {"load.magnetic_field.amplitude": [0.0, 2.0]}, {"load.magnetic_field.magnetisation": 3.0},
                   {"load.magnetic_field.profile": "alternating"}, {"head.moment": [0.0, 1.0]}):
        other = scene.with_values(values)
        traj = other.simulate()
        assert traj.success and traj.stats.build_time == 0.0, values
        assert not np.array_equal(traj.X[-1], first.X[-1]), values  # the new value was used
    assert {k for k, _ in integrator_cache.items()} == keys
    follower = Scene.from_toml_text(LOAD_SCENES["follower"])
    follower.simulate()
    again = follower.with_values({"load.follower_force.value": 30.0, "load.follower_force.amplitude": 1.0})
    assert again.simulate().stats.build_time == 0.0


def test_with_values_adds_a_load_table_and_swaps_omega_and_sperm_number():
    scene = Scene.from_toml_text(LOAD_SCENES["shear"])
    loaded = scene.with_values({"load.follower_force.value": 3.0})
    assert loaded.load.follower_force == FollowerForceLoad(value=3.0)
    heave = Scene.from_toml_text(LOAD_SCENES["heave"]).with_values({"load.base_motion.omega": 7.0})
    assert heave.load.base_motion.sperm_number is None and heave.angular_frequency() == 7.0
    with pytest.raises(SceneError, match="load.tip_forc.value: unknown table 'load.tip_forc' .*did you mean "
                                         "'load.tip_force'"):
        scene.with_values({"load.tip_forc.value": 1.0})


def test_periods_count_in_the_periodic_load_and_refuse_ambiguity():
    scene = Scene.from_toml_text(LOAD_SCENES["heave"])
    assert scene.output_times()[-1] == pytest.approx(2 * np.pi / (4.0**4 / 2.0), rel=1e-14)
    message = error_of(text(("base_motion", 'signal = "harmonic"\namplitude = [0.0, 0.1]\nomega = 10.0'),
                            filament=PINNED, time="periods = 1",
                            extra='[actuation]\ntype = "base_torque"\namplitude = 0.5\nomega = 20.0\n'))
    assert message.startswith("s.toml: time.periods: periods is ambiguous") and "load.base_motion 10" in message
    message = error_of(text(("tip_force", "value = [1.0, 0.0]"), time="periods = 1"))
    assert "time.periods: periods needs a periodic actuation" in message and "or a periodic load" in message


@pytest.mark.parametrize("scene_text, key, expected", [
    (text(("magnetic_feild", "magnetisation = 1.0")), "load.magnetic_feild",
     "unknown table [load.magnetic_feild] (did you mean 'magnetic_field'?)"),
    (text(("magnetic_field", "magnetisation = 1.0\nvalu = [1.0, 0.0]")), "load.magnetic_field.valu",
     "did you mean 'value'"),
    (text(("magnetic_field", "magnetisation = 1.0")), "load.magnetic_field.value",
     "missing: signal = 'constant' needs value"),
    (text(("magnetic_field", "value = [1.0, 0.0]")), "load.magnetic_field.magnetisation", "nothing is magnetised"),
    (text(("magnetic_field", 'magnetisation = 1.0\nprofile = "unifrom"\nvalue = [1.0, 0.0]')),
     "load.magnetic_field.profile", "unknown profile 'unifrom' (did you mean 'uniform'?)"),
    (text(("magnetic_field", 'magnetisation = 1.0\nprofile = "cos(pi*x)"\nvalue = [1.0, 0.0]')),
     "load.magnetic_field.profile", "unknown name 'x'"),
    (text(("magnetic_field", 'profile = "uniform"\nvalue = [1.0, 0.0]')), "load.magnetic_field.profile",
     "shapes the magnetisation"),
    (text(("magnetic_field", 'magnetisation = 1.0\nsignal = "harmonic"\nvalue = [1.0, 0.0]\namplitude = [0.0, 1.0]')),
     "load.magnetic_field.omega", "needs exactly one of omega"),
    (text(("magnetic_field", 'magnetisation = 1.0\nvalue = [1.0, 0.0]\nomega = 3.0')), "load.magnetic_field.omega",
     "not used by signal = 'constant'"),
    (text(("magnetic_field", 'magnetisation = 1.0\nvalue = [1.0, 0.0, 2.0]')), "load.magnetic_field.value",
     "expected a vector [x, y]"),
    (text(("magnetic_field", 'magnetisation = 1.0\nsignal = "rotatin"\nmagnitude = 1.0\nomega = 2.0')),
     "load.magnetic_field.signal", "did you mean 'rotating'"),
    (text(("follower_force", 'signal = "rotating"\nomega = 2.0')), "load.follower_force.signal",
     "one of 'constant', 'harmonic', 'sampled'"),
    (text(("follower_force", "value = [1.0, 2.0]")), "load.follower_force.value", "expected a number"),
    (text(("tip_force", 'signal = "sampled"\nt_samples = [0.0, 0.005]\nvalues = [[1.0, 0.0], [0.0, 1.0]]')),
     "load.tip_force.t_samples", "covering the time span"),
    (text(("tip_force", 'signal = "sampled"\nt_samples = [0.0, 0.01]\nvalues = [1.0, 0.0]')),
     "load.tip_force.values", "one [x, y] pair per sample"),
    (text(("head_force", "value = [1.0, 0.0]")), "load.head_force", "needs a [head] table"),
    (text(("base_motion", "value = [0.0, 0.0]")), "load.base_motion", "needs filament.base = 'pinned' or"),
    (text(("base_motion", "value = [0.0, 0.0]"), filament=PINNED, extra="[initial]\nr1 = [1.0, 0.0]\n"),
     "initial.r1", "the base moves along [load.base_motion]"),
    (text(("background_flow", 'type = "shear"')), "load.background_flow.rate", "missing: type = 'shear' needs rate"),
    (text(("background_flow", 'type = "sheer"\nrate = 1.0')), "load.background_flow.type", "did you mean 'shear'"),
    (text(("background_flow", 'type = "general"\ngradient = [[1.0, 0.0]]')), "load.background_flow.gradient",
     "expected [[G_xx, G_xy], [G_yx, G_yy]]"),
    (text(("background_flow", 'type = "shear"\nrate = 1.0\ngradient = [[1.0, 0.0], [0.0, 1.0]]')),
     "load.background_flow.gradient", "not used by type = 'shear'"),
    (text(("follower_force", 'signal = "harmonic"\nmagnitude = 1.0')), "load.follower_force.magnitude",
     "expected one of signal, value, amplitude"),
    ('name = "t"\n[filament]\nN = 4\n[load]\nmagnetic_field = 3\n[time]\nt_end = 1.0', "load.magnetic_field",
     "expected a table [load.magnetic_field]"),
    ('name = "t"\n[filament]\nN = 4\nload = 3\n[time]\nt_end = 1.0', "filament.load", "unknown key"),
    ('name = "t"\nload = 3\n[filament]\nN = 4\n[time]\nt_end = 1.0', "load", "expected tables [load.<name>]"),
    (text(head="radius = 0.05"), "head.drag_par", "missing: a head needs viscosity"),
    (text(head="radius = 0.05\nviscosity = 1.0\ndrag_par = 2.0"), "head.drag_par", "not both"),
    (text(head="radius = -0.05\nviscosity = 1.0"), "head.radius", "expected a finite number > 0"),
    (text(head="radius = 0.05\nviscosity = 1.0", filament=PINNED), "head", "a head needs filament.base = 'free'"),
    (text(head="radius = 0.05\nviscosity = 1.0\nmoment = [1.0, 0.0]"), "head.moment", "needs a field"),
    (text(head="radius = 0.05\nviscosity = 1.0\noffset = 0.1\nrotational_drag = 1.0"), "head.rotational_drag",
     "not both"),
    ('name = "t"\n[filament]\nN = 4\nhead = 1.0\n[time]\nt_end = 1.0', "filament.head",
     "a head is its own table: write [head]"),
])
def test_invalid_load_tables_name_the_key_and_the_expectation(scene_text, key, expected):
    message = error_of(scene_text)
    assert message.startswith(f"s.toml: {key}: "), message
    assert expected in message, message


def test_the_head_table_and_a_python_head_are_one():
    head = nc.Head(0.1, 1.0, 2.0, 0.01)
    in_python = Scene(filament=nc.Filament(6, head=head), time=TimeSpan(t_end=0.01))
    assert in_python.head == HeadTable(radius=0.1, drag_par=1.0, drag_perp=2.0, rotational_drag=0.01)
    assert Scene.from_toml_text(in_python.to_toml()) == in_python
    table = Scene(filament=nc.Filament(6), head=HeadTable(radius=0.1, drag_par=1.0, drag_perp=2.0,
                                                          rotational_drag=0.01), time=TimeSpan(t_end=0.01))
    assert table.filament.head == head and table == in_python
    with pytest.raises(SceneError, match="head: the filament's head .* differs from the .head. table"):
        Scene(filament=nc.Filament(6, head=head), head=HeadTable(radius=0.05, viscosity=1.0),
              time=TimeSpan(t_end=0.01))
    sphere = HeadTable(radius=0.05, viscosity=2.0, offset=0.08).build()
    assert sphere == nc.Head.sphere(0.05, 2.0, 0.08) and sphere.drag_par == pytest.approx(6 * np.pi * 2.0 * 0.05)


def test_load_tables_in_python_and_their_checks():
    scene = Scene(filament=nc.Filament(6, base="pinned"), time=TimeSpan(t_end=0.01),
                  load=Loads(background_flow=BackgroundFlowLoad(type="shear", rate=2.0),
                             magnetic_field=MagneticFieldLoad(magnetisation=1.0, value=(0.0, 1.0))))
    assert [type(d).__name__ for d in scene.load_drives()] == ["Drive", "Drive"]
    assert set(scene.drive().names) >= {"field", "magnetisation", "flow_gradient", "flow_velocity"}
    with pytest.raises(SceneError, match="load.tip_force: expected a TipForceLoad, got FollowerForceLoad"):
        Loads(tip_force=FollowerForceLoad(value=1.0))
    with pytest.raises(SceneError, match="load: expected a Loads"):
        dataclasses.replace(scene, load=None)


def test_the_schema_lists_every_load_table_with_documented_keys():
    keys = schema()
    sections = {k.section for k in keys}
    assert {"head", "load.magnetic_field", "load.tip_force", "load.follower_force", "load.line_force",
            "load.head_force", "load.base_motion", "load.background_flow"} <= sections
    assert all(k.type_text and k.doc for k in keys if k.section.startswith("load.") or k.section == "head")
    assert [k.name for k in keys if k.section == "load.follower_force"][:2] == ["signal", "value"]


def test_nlink_run_with_loads_writes_its_figures(tmp_path, capsys):
    path = tmp_path / "mag.toml"
    path.write_text(LOAD_SCENES["magnetic head"].replace('name = "t"', 'name = "mag"')
                    + '[output]\nfigures = ["snapshots", "trajectory"]\ndpi = 40\n')
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-progress"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["mag.npz", "mag_snapshots.png", "mag_trajectory.png"]
    again = nc.load(out / "mag.npz")
    assert Scene.from_toml_text(again.metadata["scene"]) == Scene.from_toml(path)
    assert again.filament.head == nc.Head.sphere(0.05, 1.0)
    capsys.readouterr()
    path.write_text(text(("magnetic_field", "magnetisation = 1.0\nvalu = [1.0, 0.0]")))
    assert main(["run", str(path), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "load.magnetic_field.valu: unknown key (did you mean 'value'?)" in err[0], err
