"""Tests of bistable_robot.sim.mjcb: per-model dispatch of MuJoCo's global actuator callbacks."""

import copy

import mujoco
import numpy as np
import pytest

from bistable_robot.sim import mjcb

DT_S = 1e-3
MASS_KG = 1.0

# A 1 kg slider without gravity, driven by one actuator whose gain/bias are Python.
OSC_XML = """
<mujoco>
  <option timestep="{dt}" gravity="0 0 0"/>
  <worldbody>
    <body>
      <joint name="x" type="slide" axis="1 0 0"/>
      <geom type="sphere" size="0.01" mass="{m}"/>
    </body>
  </worldbody>
  <actuator>
    <general joint="x" {act}/>
  </actuator>
</mujoco>
"""
USER_ACT = 'gaintype="user" biastype="user"'


def affine_act(k: float) -> str:
    # force = 0 * ctrl + (0 - k * length + 0 * velocity); length = qpos for gear 1.
    return f'gaintype="fixed" gainprm="0" biastype="affine" biasprm="0 {-k!r} 0"'


def osc_xml(act: str) -> str:
    return OSC_XML.format(dt=DT_S, m=MASS_KG, act=act)


def spring(k: float):
    def bias(m, d, i):
        return -k * d.qpos[0]

    return bias


def zero_gain(m, d, i):
    return 0.0


def run(model, data, n, x0=0.01):
    """Trajectory qpos[0] of n steps from rest at x0 (m)."""
    mujoco.mj_resetData(model, data)
    data.qpos[0] = x0
    out = np.empty(n)
    for j in range(n):
        mujoco.mj_step(model, data)
        out[j] = data.qpos[0]
    return out


@pytest.fixture(autouse=True)
def no_leak():
    """Every test starts and ends with no registration and no callback installed."""
    assert mjcb.n_registered() == 0
    yield
    leaked = mjcb.n_registered()
    for h in list(mjcb._HANDLES.values()):
        mjcb.unregister(h)
    assert leaked == 0, "a test left a registration behind"
    for slot in ("act_gain", "act_bias", "act_dyn", "control"):
        assert getattr(mujoco, f"get_mjcb_{slot}")() is None


def test_user_bias_matches_builtin_affine_bit_for_bit_and_analytic():
    k = 40.0  # N/m, omega = 6.32 rad/s
    n = 2000
    ref_model = mujoco.MjModel.from_xml_string(osc_xml(affine_act(k)))
    ref = run(ref_model, mujoco.MjData(ref_model), n)

    model = mujoco.MjModel.from_xml_string(osc_xml(USER_ACT))
    data = mujoco.MjData(model)
    with mjcb.register(model, gain=zero_gain, bias=spring(k)):
        traj = run(model, data, n)
        mujoco.mj_forward(model, data)
        assert data.actuator_force[0] == -k * data.qpos[0]
    np.testing.assert_array_equal(traj, ref)

    # Semi-implicit Euler of x'' = -k/m x, omega dt = 0.006, 2 periods: 1 % of the amplitude
    # (measured 0.32 %).
    t = DT_S * np.arange(1, n + 1)
    exact = 0.01 * np.cos(np.sqrt(k / MASS_KG) * t)
    assert np.max(np.abs(traj - exact)) < 0.01 * 0.01


def test_callback_sees_caller_wrappers_and_address_key():
    model = mujoco.MjModel.from_xml_string(osc_xml(USER_ACT))
    data = mujoco.MjData(model)
    seen = []

    def bias(m, d, i):
        seen.append((m, d, i, m._address))
        return 0.0

    with mjcb.register(model, bias=bias) as h:
        assert h.key == model._address and h.active and mjcb.is_registered(model)
        mujoco.mj_forward(model, data)
        # A deep copy is another mjModel: another address, not registered, fallback bias 0.
        twin = copy.deepcopy(model)
        assert twin._address != model._address and not mjcb.is_registered(twin)
        twin_data = mujoco.MjData(twin)
        twin_data.qpos[0] = 0.5
        mujoco.mj_forward(twin, twin_data)
        assert twin_data.actuator_force[0] == 0.0
    assert not h.active
    assert len(seen) == 1
    m, d, i, addr = seen[0]
    assert m is model and d is data and i == 0 and addr == model._address


def test_two_models_different_k_alternate_equal_alone_bit_for_bit():
    n = 1500
    ks = (40.0, 90.0)
    models = [mujoco.MjModel.from_xml_string(osc_xml(USER_ACT)) for _ in ks]
    datas = [mujoco.MjData(m) for m in models]

    alone = []
    for model, data, k in zip(models, datas, ks, strict=True):
        with mjcb.register(model, gain=zero_gain, bias=spring(k)):
            alone.append(run(model, data, n))
    assert not np.array_equal(alone[0], alone[1])

    handles = [
        mjcb.register(model, gain=zero_gain, bias=spring(k)) for model, k in zip(models, ks, strict=True)
    ]
    try:
        for model, data in zip(models, datas, strict=True):
            mujoco.mj_resetData(model, data)
            data.qpos[0] = 0.01
        together = np.empty((2, n))
        for j in range(n):
            for r, (model, data) in enumerate(zip(models, datas, strict=True)):
                mujoco.mj_step(model, data)
                together[r, j] = data.qpos[0]
    finally:
        for h in handles:
            mjcb.unregister(h)
    np.testing.assert_array_equal(together[0], alone[0])
    np.testing.assert_array_equal(together[1], alone[1])


USER_ALL_XML = osc_xml('gaintype="user" biastype="user" dyntype="user" actdim="2"')


def test_compile_with_user_types_while_installed():
    model = mujoco.MjModel.from_xml_string(osc_xml(USER_ACT))
    with mjcb.register(model, bias=spring(1.0)):
        assert mjcb.installed()
        # Trap 2 as measured on mujoco 4.0.1: the bare compiler call fails...
        with pytest.raises(ValueError, match="Python exception raised"):
            mujoco.MjModel.from_xml_string(USER_ALL_XML)
        # ...and the helpers work, leaving the trampolines installed afterwards.
        m2 = mjcb.compile_model(USER_ALL_XML)
        m3 = mjcb.compile_spec(mujoco.MjSpec.from_string(USER_ALL_XML))
        with mjcb.suspended():
            assert not mjcb.installed()
            m4 = mujoco.MjModel.from_xml_string(USER_ALL_XML)
        assert mjcb.installed()
        for m in (m2, m3, m4):
            assert m.nu == 1 and m.na == 2 and m.actuator_gaintype[0] == mujoco.mjtGain.mjGAIN_USER
        # The freshly compiled, unregistered model steps with the bias slot's fallback (0)
        # and, in the gain slot that nothing registered and so is not installed, MuJoCo's
        # own default gain 1: force = 1 * act[last].
        assert mjcb.installed_slots() == ("act_bias",)
        d2 = mujoco.MjData(m2)
        d2.ctrl[0] = 1.0
        d2.act[:] = 1.0
        mujoco.mj_step(m2, d2)
        assert d2.actuator_force[0] == 1.0 and np.all(d2.act == 1.0)


def test_only_slots_with_registrations_are_installed():
    """MuJoCo calls Python only for the slots some model uses (issue: the control slot was
    installed for everyone, a Python call per step for nothing, and mujoco.batch refused)."""
    a = mujoco.MjModel.from_xml_string(osc_xml(USER_ACT))
    b = mujoco.MjModel.from_xml_string(osc_xml(USER_ACT))
    with mjcb.register(a, bias=spring(1.0)):
        assert mjcb.installed_slots() == ("act_bias",)
        assert mujoco.get_mjcb_control() is None and mujoco.get_mjcb_act_dyn() is None
        with mjcb.register(b, gain=zero_gain, control=lambda m, d: None):
            assert mjcb.installed_slots() == ("act_gain", "act_bias", "control")
        assert mjcb.installed_slots() == ("act_bias",)
    assert mjcb.installed_slots() == ()


def test_load_model_xml_and_mjb_while_installed(tmp_path):
    xml_path = tmp_path / "m.xml"
    xml_path.write_text(USER_ALL_XML)
    ref = mujoco.MjModel.from_xml_string(USER_ALL_XML)
    mjb_path = tmp_path / "m.mjb"
    mujoco.mj_saveModel(ref, str(mjb_path), None)
    with mjcb.register(ref, bias=spring(1.0)):
        assert mjcb.load_model(xml_path).na == 2
        assert mjcb.load_model(mjb_path).na == 2
        assert mjcb.installed()


TAUS_S = (0.02, 0.005)


def filter_pair_xml(gain: float) -> str:
    return osc_xml(f'dyntype="user" actdim="2" gaintype="fixed" gainprm="{gain!r}" biastype="none"')


def test_dyn_actdim2_written_act_dot_gives_exact_first_order_filters():
    model = mujoco.MjModel.from_xml_string(filter_pair_xml(gain=3.0))
    data = mujoco.MjData(model)
    decay = np.array([1.0 - np.exp(-DT_S / tau) for tau in TAUS_S]) / DT_S

    def dyn(m, d, i):
        adr, n = m.actuator_actadr[i], m.actuator_actnum[i]
        # Exact-exponential rate (docs/sources.md, Euler activations): Euler lands on the exact value.
        d.act_dot[adr : adr + n] = (d.ctrl[i] - d.act[adr : adr + n]) * decay

    with mjcb.register(model, dyn=dyn):
        data.ctrl[0] = 2.0
        n = 50
        for _ in range(n):
            mujoco.mj_step(model, data)
        mujoco.mj_forward(model, data)
    t = n * DT_S
    exact = 2.0 * (1.0 - np.exp(-t / np.array(TAUS_S)))
    np.testing.assert_allclose(data.act, exact, rtol=1e-12)
    # Trap 3: the gain multiplies only the LAST activation element.
    assert data.actuator_force[0] == pytest.approx(3.0 * data.act[1], rel=1e-15)


def test_dyn_actdim2_return_value_is_ignored_trap3():
    model = mujoco.MjModel.from_xml_string(filter_pair_xml(gain=1.0))
    data = mujoco.MjData(model)
    with mjcb.register(model, dyn=lambda m, d, i: 5.0):
        data.ctrl[0] = 1.0
        for _ in range(10):
            mujoco.mj_step(model, data)
    np.testing.assert_array_equal(data.act, [0.0, 0.0])


def test_dyn_actdim1_return_value_is_act_dot():
    model = mujoco.MjModel.from_xml_string(osc_xml('dyntype="user" gaintype="fixed" biastype="none"'))
    data = mujoco.MjData(model)
    with mjcb.register(model, dyn=lambda m, d, i: 5.0):
        for _ in range(10):
            mujoco.mj_step(model, data)
    assert data.act[0] == pytest.approx(10 * DT_S * 5.0, rel=1e-14)


def test_exception_in_callback_surfaces_from_step_and_forward():
    model = mujoco.MjModel.from_xml_string(osc_xml(USER_ACT))
    data = mujoco.MjData(model)

    def bad_bias(m, d, i):
        raise ZeroDivisionError("stiffness table empty")

    with mjcb.register(model, bias=bad_bias):
        with pytest.raises(ZeroDivisionError, match="stiffness table empty") as info:
            mujoco.mj_step(model, data)
        assert data.time == 0.0  # the step was aborted before integration
        assert any("mjcb_act_bias" in s and "actuator 0" in s for s in info.value.__notes__)
        with pytest.raises(ZeroDivisionError, match="stiffness table empty"):
            mujoco.mj_forward(model, data)
    # The process and the model stay usable.
    with mjcb.register(model, bias=spring(1.0)):
        mujoco.mj_resetData(model, data)
        mujoco.mj_step(model, data)
    assert data.time == DT_S


def test_exception_in_control_callback_surfaces():
    model = mujoco.MjModel.from_xml_string(osc_xml(USER_ACT))
    data = mujoco.MjData(model)

    def control(m, d):
        d.ctrl[5] = 1.0  # out of range: one actuator

    with mjcb.register(model, control=control), pytest.raises(IndexError) as info:
        mujoco.mj_step(model, data)
    assert any("mjcb_control" in s for s in info.value.__notes__)


def test_control_callback_drives_ctrl():
    model = mujoco.MjModel.from_xml_string(osc_xml(USER_ACT))
    data = mujoco.MjData(model)

    def control(m, d):
        d.ctrl[0] = 0.25

    with mjcb.register(model, gain=lambda m, d, i: 2.0, control=control):
        mujoco.mj_step(model, data)
    assert data.ctrl[0] == 0.25 and data.actuator_force[0] == 0.5


def test_unregister_restores_fallback_and_uninstalls():
    model = mujoco.MjModel.from_xml_string(osc_xml(USER_ACT))
    other = mujoco.MjModel.from_xml_string(osc_xml(USER_ACT))
    data = mujoco.MjData(model)
    h_other = mjcb.register(other, bias=lambda m, d, i: 7.0)
    h = mjcb.register(model, bias=lambda m, d, i: 5.0)
    mujoco.mj_forward(model, data)
    assert data.actuator_force[0] == 5.0
    mjcb.unregister(h)
    mjcb.unregister(h)  # a second unregister is a no-op
    assert mjcb.installed() and mjcb.n_registered() == 1
    mujoco.mj_forward(model, data)  # trampolines installed, model unknown: fallback 0
    assert data.actuator_force[0] == 0.0
    mjcb.unregister(h_other)
    assert not mjcb.installed() and mjcb.n_registered() == 0
    mujoco.mj_forward(model, data)  # nothing installed: MuJoCo's own 0
    assert data.actuator_force[0] == 0.0
    # The stale handle cannot remove a newer registration of the same model.
    h2 = mjcb.register(model, bias=lambda m, d, i: 1.0)
    mjcb.unregister(h)
    assert h2.active
    mjcb.unregister(h2)


def test_register_rejects_bad_input_and_foreign_callback():
    model = mujoco.MjModel.from_xml_string(osc_xml(USER_ACT))
    with pytest.raises(ValueError, match="at least one"):
        mjcb.register(model)
    with pytest.raises(TypeError, match="bias must be callable"):
        mjcb.register(model, bias=3.0)
    with mjcb.register(model, bias=spring(1.0)), pytest.raises(ValueError, match="already registered"):
        mjcb.register(model, gain=zero_gain)

    def foreign(m, d, i):
        return 0.0

    mujoco.set_mjcb_act_bias(foreign)
    try:
        with pytest.raises(RuntimeError, match="mjcb_act_bias is already set"):
            mjcb.register(model, bias=spring(1.0))
    finally:
        mujoco.set_mjcb_act_bias(None)
    assert mjcb.n_registered() == 0


def test_trap2_python_callback_is_never_entered_during_compilation():
    """Why no tolerant trampoline can fix trap 2: the bindings fail before calling Python."""
    calls = []

    def tolerant(m, d, i):
        calls.append(i)
        return 0.0

    mujoco.set_mjcb_act_bias(tolerant)
    try:
        with pytest.raises(ValueError, match="Python exception raised"):
            mujoco.MjModel.from_xml_string(osc_xml('biastype="user"'))
        mujoco.MjModel.from_xml_string(osc_xml('gaintype="user"'))  # other slots are harmless
    finally:
        mujoco.set_mjcb_act_bias(None)
    assert calls == []
