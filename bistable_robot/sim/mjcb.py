"""The one owner of MuJoCo's process-global Python callbacks, with per-model dispatch.

``mujoco.set_mjcb_act_gain``, ``set_mjcb_act_bias``, ``set_mjcb_act_dyn`` and
``set_mjcb_control`` each hold ONE callable for the whole process
(docs/sources.md, Callbacks are process-global). This module
installs one trampoline in each slot some registered model uses (no other: an installed slot
costs a Python call per step, and makes ``mujoco.batch`` refuse the model); each trampoline
looks the model up in a dict and calls the functions registered for that model, so several
simulators with different parameters can live and step in one process::

    handle = mjcb.register(model, bias=lambda m, d, i: -k * d.qpos[0])
    mujoco.mj_step(model, data)
    mjcb.unregister(handle)          # or: with mjcb.register(...): ...

Other code must never call ``mujoco.set_mjcb_*`` itself; :func:`register` refuses to install
over a foreign callback.

**The compiled law** (:mod:`bistable_robot.sim.compiled`) is registered as ``compiled_bias``: its C
function goes into the bias slot itself, so MuJoCo calls C with no Python in between, and it
dispatches per model on its own (it reads its parameters from the model). While models with a
Python bias are registered too, the C function is written into MuJoCo's slot in front of the
bindings' bias trampoline (which the bindings still report as installed) and hands every model
without the law on to it: both kinds step in one process.

Callback signatures (``i`` is the actuator id):

=========  =============================  ====================================================
slot       signature                      contract
=========  =============================  ====================================================
gain       ``f(model, data, i) -> float``  gain of actuator ``i``; force = gain * act[last] (if
                                          it has activation) or gain * ctrl, plus bias
bias       ``f(model, data, i) -> float``  bias force of actuator ``i`` (N or N m)
dyn        ``f(model, data, i) -> float``  ``actdim == 1``: the return value is act_dot.
                                          ``actdim > 1``: the return value is IGNORED by
                                          MuJoCo; write ``data.act_dot[adr:adr + n]`` with
                                          ``adr = model.actuator_actadr[i]``,
                                          ``n = model.actuator_actnum[i]``
control    ``f(model, data) -> None``     sets ``data.ctrl`` before actuation
=========  =============================  ====================================================

Measured on mujoco 4.0.1 (tests/sim/test_mjcb.py checks each):

* **Model identity.** Inside a callback the bindings pass the very same ``MjModel``/``MjData``
  wrapper objects the caller holds; the dispatch key is ``model._address`` (the address of
  the underlying ``mjModel``), which is unique among live models. A registration holds a
  strong reference to its model, so the address cannot be reused while registered. A copy
  (``copy.deepcopy``) or a reloaded model has a new address and needs its own registration.
* **Unknown models** (no registration, or no function for that slot) get, in an installed
  slot, gain 0.0, bias 0.0, act_dot untouched (dyn returns 0.0, which is act_dot for actdim
  1), and no control; in a slot that no model registered (not installed), MuJoCo's own
  defaults: gain 1, bias 0, act_dot 0.
* **Trap 2 (google-deepmind/mujoco#1014).** Compiling an MJCF with ``gaintype``/``biastype``/
  ``dyntype="user"`` while a Python callback for that slot is installed fails with
  ``ValueError: Error: engine error: Python exception raised``, from
  ``MjModel.from_xml_string``, ``from_xml_path`` and ``MjSpec.compile``. The Python
  trampoline is never entered (the bindings fail before calling it, on the compiler's
  unwrapped ``mjData``), so no tolerant trampoline can fix it. Loading an ``.mjb``
  (``from_binary_path``), ``copy.deepcopy(model)``, ``MjData(model)`` and ``mj_resetData`` do
  not trigger it. Fix: compile with :func:`compile_model` / :func:`load_model` /
  :func:`compile_spec`, or inside ``with mjcb.suspended():`` (e.g. around a gymnasium env
  constructor), which uninstall the trampolines around compilation.
* **Trap 3.** With ``dyntype="user"`` and ``actdim > 1`` the return value of the dyn callback
  is ignored and ``act_dot`` stays 0 unless the callback writes it; the gain multiplies only
  the last activation element.
* **Exceptions.** An exception raised in a callback propagates out of ``mujoco.mj_step`` /
  ``mj_forward`` as the same exception (type and message kept); the process survives. The
  trampolines add a note naming the slot, actuator id and model address. The step is
  aborted before integration (``data.time`` unchanged) but ``data`` may be partly updated:
  treat it as invalid, reset it. No wrapper around ``mj_step`` is needed.

**Threads.** Callbacks and threads do not mix (docs/sources.md, Threads): every Python callback takes
the GIL, so ``mujoco.rollout`` with several threads runs slower than one, and ``mujoco.batch``
refuses Python callbacks. The registry is a plain dict without locks: register, unregister and
step from one thread. Parallelise with processes and register inside each worker.

**Cost.** A dispatch is one attribute read, one dict lookup and one extra Python call per
actuator per slot per step; the dispatch itself allocates nothing. Measured (one process, 1-dof
slider, 2e5 steps, best of 5): built-in ``biastype="affine"`` 0.66-0.71 M steps/s; a bare global
Python bias callback 0.64-0.68 of that; the same through this dispatch 0.47-0.50 of it (about
0.8 us per dispatched call more than the bare callback); user gain + user bias 0.38-0.40.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import mujoco

ActuatorCallback = Callable[[mujoco.MjModel, mujoco.MjData, int], float]
ControlCallback = Callable[[mujoco.MjModel, mujoco.MjData], None]

# model._address -> function, one dict per slot, read by the trampolines on every call.
_GAIN: dict[int, ActuatorCallback] = {}
_BIAS: dict[int, ActuatorCallback] = {}
_DYN: dict[int, ActuatorCallback] = {}
_CONTROL: dict[int, ControlCallback] = {}
# model._address -> the compiled law (bistable_robot.sim.compiled.CompiledLaw), whose C function
# MuJoCo calls itself in the bias slot, no Python in between: one function serves every model
# (it reads its parameters from the model), so the slot holds it while any model uses it.
_COMPILED_BIAS: dict[int, object] = {}
# model._address -> live handle (keeps the model alive, so its address is not reused).
_HANDLES: dict[int, Handle] = {}


def _note(exc: BaseException, slot: str, model: mujoco.MjModel, i: int | None) -> None:
    where = f"actuator {i} " if i is not None else ""
    exc.add_note(f"raised in the mjcb_{slot} callback for {where}of the model at {model._address:#x}")


def _gain(m: mujoco.MjModel, d: mujoco.MjData, i: int) -> float:
    f = _GAIN.get(m._address)
    if f is None:
        return 0.0
    try:
        return f(m, d, i)
    except BaseException as exc:
        _note(exc, "act_gain", m, i)
        raise


def _bias(m: mujoco.MjModel, d: mujoco.MjData, i: int) -> float:
    f = _BIAS.get(m._address)
    if f is None:
        return 0.0
    try:
        return f(m, d, i)
    except BaseException as exc:
        _note(exc, "act_bias", m, i)
        raise


def _dyn(m: mujoco.MjModel, d: mujoco.MjData, i: int) -> float:
    f = _DYN.get(m._address)
    if f is None:
        return 0.0
    try:
        r = f(m, d, i)
    except BaseException as exc:
        _note(exc, "act_dyn", m, i)
        raise
    # For actdim > 1 MuJoCo ignores the value; the function wrote act_dot itself.
    return 0.0 if r is None else r


def _control(m: mujoco.MjModel, d: mujoco.MjData) -> None:
    f = _CONTROL.get(m._address)
    if f is None:
        return
    try:
        f(m, d)
    except BaseException as exc:
        _note(exc, "control", m, None)
        raise


_SLOTS = (
    ("act_gain", _gain, _GAIN),
    ("act_bias", _bias, _BIAS),
    ("act_dyn", _dyn, _DYN),
    ("control", _control, _CONTROL),
)


def _installed_in(slot: str, trampoline):
    """What this module installs in ``slot`` through the bindings: the trampoline, or the
    compiled law's function while only compiled models need the bias slot."""
    if slot == "act_bias" and _COMPILED_BIAS and not _BIAS:
        return next(iter(_COMPILED_BIAS.values())).bias
    return trampoline


def _ours(slot: str, trampoline) -> tuple:
    return (trampoline, *(law.bias for law in _COMPILED_BIAS.values() if slot == "act_bias"))


def _serve_compiled() -> None:
    """With compiled and Python-bias models both registered, the compiled law goes in front of
    the bindings' bias trampoline, which it calls for the models without the law; else it has
    no fallback. Run after every change to the bias slot."""
    for law in {id(law): law for law in _COMPILED_BIAS.values()}.values():
        law.serve_python_too(bool(_BIAS) and mujoco.get_mjcb_act_bias() is _bias)


def _sync() -> None:
    """Install the trampoline of every slot with a registration (the compiled law's function
    where only compiled models use the bias slot, in front of the trampoline where both kinds
    do), and uninstall the others: MuJoCo calls Python only where some model needs it (an installed control
    trampoline alone costs about 0.9 us a step, and any installed slot makes ``mujoco.batch``
    refuse the model)."""
    for slot, trampoline, table in _SLOTS:
        current = getattr(mujoco, f"get_mjcb_{slot}")()
        used = table or (slot == "act_bias" and _COMPILED_BIAS)
        if used and current is not None and not any(current is f for f in _ours(slot, trampoline)):
            raise RuntimeError(
                f"mujoco.mjcb_{slot} is already set to {current!r} by someone else; "
                "bistable_robot.sim.mjcb owns the MuJoCo callbacks, register through it instead"
            )
    for slot, trampoline, table in _SLOTS:
        current = getattr(mujoco, f"get_mjcb_{slot}")()
        if table or (slot == "act_bias" and _COMPILED_BIAS):
            getattr(mujoco, f"set_mjcb_{slot}")(_installed_in(slot, trampoline))
        elif any(current is f for f in _ours(slot, trampoline)):
            getattr(mujoco, f"set_mjcb_{slot}")(None)
    _serve_compiled()


@dataclass(frozen=True, eq=False)
class Handle:
    """One model's registration; returned by :func:`register`.

    Also a context manager: leaving the ``with`` block unregisters.

    Attributes:
        model: the registered model (held strongly while registered).
        key: ``model._address``, the dispatch key.
    """

    model: mujoco.MjModel = field(repr=False)
    key: int

    @property
    def active(self) -> bool:
        """True while this handle is the model's live registration."""
        return _HANDLES.get(self.key) is self

    def __enter__(self) -> Handle:
        return self

    def __exit__(self, *exc_info: object) -> None:
        unregister(self)


def register(
    model: mujoco.MjModel,
    *,
    gain: ActuatorCallback | None = None,
    bias: ActuatorCallback | None = None,
    dyn: ActuatorCallback | None = None,
    control: ControlCallback | None = None,
    compiled_bias: object | None = None,
) -> Handle:
    """Route MuJoCo's user-actuator callbacks for ``model`` to the given functions.

    Installs the trampoline of each slot given (only those: a slot no model uses stays empty,
    so MuJoCo does not call Python for it). A slot left ``None`` gets the fallback (0.0 /
    no-op) for this model if another model installed it.

    Args:
        model: the compiled model; every ``MjData`` made from it is served.
        gain: ``f(model, data, actuator_id) -> float`` for ``gaintype="user"``.
        bias: ``f(model, data, actuator_id) -> float`` for ``biastype="user"``.
        dyn: ``f(model, data, actuator_id) -> float`` for ``dyntype="user"``; with
            ``actdim > 1`` it must write ``data.act_dot[adr:adr + n]`` itself.
        control: ``f(model, data) -> None`` run before actuation on every step.
        compiled_bias: The compiled law (:class:`bistable_robot.sim.compiled.CompiledLaw`), MuJoCo's
            bias for this model with no Python in between; instead of ``bias``. While models
            with a Python ``bias`` are registered too, the law sits in front of the bias
            trampoline and hands them on to it.

    Returns:
        The :class:`Handle`; pass it to :func:`unregister` or use it as a context manager.

    Raises:
        ValueError: the model is already registered, or no function was given, or both
            ``bias`` and ``compiled_bias``.
        TypeError: a given function is not callable.
        RuntimeError: a callback not owned by this module is installed in MuJoCo.
    """
    if not isinstance(model, mujoco.MjModel):
        raise TypeError(f"model must be a mujoco.MjModel, got {type(model).__name__}")
    given = {"gain": gain, "bias": bias, "dyn": dyn, "control": control}
    if all(f is None for f in given.values()) and compiled_bias is None:
        raise ValueError("register needs at least one of gain, bias, dyn, control, compiled_bias")
    if compiled_bias is not None and bias is not None:
        raise ValueError("register takes bias or compiled_bias for a model, not both")
    for name, f in given.items():
        if f is not None and not callable(f):
            raise TypeError(f"{name} must be callable, got {type(f).__name__}")
    key = model._address
    if key in _HANDLES:
        raise ValueError(
            f"model at {key:#x} is already registered; unregister its handle first "
            "(a copy of the model has its own address and can be registered)"
        )
    tables = ((_GAIN, gain), (_BIAS, bias), (_DYN, dyn), (_CONTROL, control), (_COMPILED_BIAS, compiled_bias))
    for table, f in tables:
        if f is not None:
            table[key] = f
    try:
        _sync()
    except RuntimeError:  # a foreign callback in a slot: this registration never happened
        for table, _ in tables:
            table.pop(key, None)
        raise
    handle = Handle(model=model, key=key)
    _HANDLES[key] = handle
    return handle


def unregister(handle: Handle) -> None:
    """Remove a registration; the model gets the fallback again.

    Unregistering a handle that is no longer active is a no-op. A slot's trampoline is
    uninstalled when its last registration goes, leaving MuJoCo with no Python callback there.
    """
    if _HANDLES.get(handle.key) is not handle:
        return
    del _HANDLES[handle.key]
    for _, _, table in _SLOTS:
        table.pop(handle.key, None)
    law = _COMPILED_BIAS.pop(handle.key, None)
    if law is not None and mujoco.get_mjcb_act_bias() is law.bias:
        mujoco.set_mjcb_act_bias(None)  # _sync puts back what the others need
    if law is not None and not _COMPILED_BIAS:
        law.serve_python_too(False)
    _sync()


def is_registered(model: mujoco.MjModel) -> bool:
    """True if ``model`` (by address) has a live registration."""
    return model._address in _HANDLES


def n_registered() -> int:
    """Number of live registrations in the process."""
    return len(_HANDLES)


def installed_slots() -> tuple[str, ...]:
    """The slots (``act_gain``, ``act_bias``, ``act_dyn``, ``control``) whose trampoline MuJoCo
    currently calls: exactly those with a registration, outside :func:`suspended`."""
    return tuple(
        slot
        for slot, t, _ in _SLOTS
        if any(getattr(mujoco, f"get_mjcb_{slot}")() is f for f in _ours(slot, t))
    )


def installed() -> bool:
    """True if MuJoCo currently calls into this module for some slot."""
    return bool(installed_slots())


@contextlib.contextmanager
def suspended() -> Iterator[None]:
    """Uninstall the trampolines for the duration of the block, then restore them.

    Use around anything that compiles an MJCF with user actuator types (trap 2), e.g. a
    gymnasium ``MujocoEnv`` constructor. Do not step registered models inside the block:
    their user gain/bias/dyn then read as zero. Nests.
    """
    saved = [(slot, getattr(mujoco, f"get_mjcb_{slot}")()) for slot, _, _ in _SLOTS]
    for slot, _, _ in _SLOTS:
        getattr(mujoco, f"set_mjcb_{slot}")(None)
    try:
        yield
    finally:
        for slot, f in saved:
            getattr(mujoco, f"set_mjcb_{slot}")(f)
        _serve_compiled()


def compile_model(xml: str, assets: dict[str, bytes] | None = None) -> mujoco.MjModel:
    """``MjModel.from_xml_string`` that works while callbacks are installed (trap 2)."""
    with suspended():
        if assets is None:
            return mujoco.MjModel.from_xml_string(xml)
        return mujoco.MjModel.from_xml_string(xml, assets)


def load_model(path: str | os.PathLike[str]) -> mujoco.MjModel:
    """Load an ``.xml`` (compiled) or ``.mjb`` file while callbacks are installed.

    Raises:
        ValueError: naming the path, if it does not exist or MuJoCo cannot parse or compile it.
    """
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise ValueError(f"path={path!r} does not exist or is not a file; a MuJoCo .xml or .mjb is required")
    with suspended():
        try:
            if path.endswith(".mjb"):
                return mujoco.MjModel.from_binary_path(path)
            return mujoco.MjModel.from_xml_path(path)
        except ValueError as error:
            first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
            raise ValueError(f"path={path!r} is not a model MuJoCo can load: {first}") from error


def compile_spec(spec: mujoco.MjSpec) -> mujoco.MjModel:
    """``spec.compile()`` while callbacks are installed (trap 2)."""
    with suspended():
        return spec.compile()
