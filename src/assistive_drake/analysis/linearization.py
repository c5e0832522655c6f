"""Linearisation of a Drake system, or of a simulated diagram's closed loop or one of its
subsystems, about a state: the poles of ``assistive-drake linearize``.

:func:`linearize_at` simulates a built diagram to a time t₀ (0: the initial state, after
``Simulator.Initialize()`` and the updates due at t = 0 — a system that starts on its first
sample, like the momentum observer, would otherwise show its reset instead of its law), then
linearises either the whole closed loop (the root diagram, no inputs) or a subsystem (found
at any depth, e.g. a system inside the sub-diagram ``station``; ``station/plant`` names it by
path) about that state; a subsystem's input ports are fixed at the values their upstream
systems give them there. :func:`report_lines` says what the poles are.

How (:func:`linearize`):

- a system Drake's ``Linearize`` accepts (only continuous state, or one discrete group with
  one periodic update) goes through ``FirstOrderTaylorApproximation``;
- any other discrete or hybrid system — a diagram of several 1 kHz laws and a discrete
  ``MultibodyPlant`` has several discrete groups, and the plant updates them with an
  unrestricted event, so ``Linearize`` refuses it — is linearised as its *period map*: the
  AutoDiffXd copy of the system is simulated over one period dt (the least common multiple
  of its update periods, if they differ) from the state x₀ seeded with derivatives, so that
  A = ∂x(t₀ + dt)/∂x₀ exactly. Its poles are discrete (z; s = ln(z)/dt is the continuous
  equivalent). Abstract state (the plant's step memory, a mode) is held at its value.
- ``method="fd"``: the same period map by central finite differences on the double system,
  for diagrams with systems that do not support AutoDiffXd. With ``method="auto"`` the
  closed loop falls back to it, saying so; a subsystem is refused, naming the systems that
  are not AutoDiffXd-convertible.
"""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction

import numpy as np
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import InitializeParams, Simulator, Simulator_
from pydrake.systems.framework import (Diagram, InputPortSelection, OutputPortSelection,
                                       PortDataType)
from pydrake.systems.primitives import FirstOrderTaylorApproximation

from .pole_plots import format_pole_table, pole_modes

__all__ = ["LinearizeError", "Linearization", "find_subsystem", "hyperperiod", "linearize",
           "linearize_at", "report_lines", "subsystem_context", "subsystem_paths"]

#: What a failing Drake call raises (pydrake reports a failed DRAKE_DEMAND as SystemExit).
_FAILURES = (Exception, SystemExit)


class LinearizeError(Exception):
    """A one-line reason why a system cannot be linearised (the CLI exits 2 with it)."""


@dataclasses.dataclass
class Linearization:
    """The linear model of a system about a state: x⁺ = A x (discrete) or ẋ = A x."""
    name: str
    """The system's path in the diagram (the diagram's name for the closed loop)."""
    A: np.ndarray
    period: float
    """dt of the map x(t₀) → x(t₀ + dt); 0 for a continuous-time model."""
    method: str
    """``FirstOrderTaylorApproximation``, ``AutoDiffXd period map`` or ``finite differences``."""
    time: float
    """t₀, s."""
    states: list[tuple[str, int]]
    """(system path, number of states) in the order of A's rows."""
    drift: np.ndarray
    """How far from rest: x(t₀ + dt) − x₀ (discrete) or ẋ (continuous) at x₀."""
    notes: list[str] = dataclasses.field(default_factory=list)

    @property
    def residual(self) -> float:
        """max |drift|: 0 at an equilibrium."""
        return float(np.max(np.abs(self.drift), initial=0.0))

    def state_name(self, index: int) -> str:
        """``system[i]``: which system's state row ``index`` of A is."""
        k = 0
        for path, n in self.states:
            if index < k + n:
                return f"{path}[{index - k}]"
            k += n
        return f"[{index}]"

    @property
    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.A) if self.A.size else np.zeros(0, dtype=complex)

    @property
    def discrete(self) -> bool:
        return self.period > 0


# --- finding systems -----------------------------------------------------------------------

def _children(diagram):
    for system in diagram.GetSystems():
        yield system, isinstance(system, Diagram)


def subsystem_paths(diagram, prefix: str = "") -> list[str]:
    """Paths (``station/plant``) of every system inside ``diagram``, depth first."""
    paths = []
    for system, nested in _children(diagram):
        path = f"{prefix}{system.get_name()}"
        paths.append(path)
        if nested:
            paths.extend(subsystem_paths(system, prefix=f"{path}/"))
    return paths


def find_subsystem(diagram, name: str):
    """(system, path) of the subsystem ``name``: a path (``station/plant``), or a name that is
    unique at any depth. Raises :class:`LinearizeError` listing the names that exist."""
    paths = subsystem_paths(diagram)
    if "/" in name:
        matches = [p for p in paths if p == name]
    else:
        matches = [p for p in paths if p.rsplit("/", 1)[-1] == name]
    if not matches:
        raise LinearizeError(f"no system named {name!r} in diagram "
                             f"{diagram.get_name()!r}; systems: {', '.join(paths)}")
    if len(matches) > 1:
        raise LinearizeError(f"{name!r} is ambiguous in diagram {diagram.get_name()!r}: "
                             f"{', '.join(matches)} (name one by its path)")
    system = diagram
    for part in matches[0].split("/"):
        system = system.GetSubsystemByName(part)
    return system, matches[0]


def _leaves(system, context=None, prefix: str = ""):
    """(path, leaf, leaf context or None) of every leaf system, depth first (the order of
    the state vectors); ``context`` is ``system``'s."""
    if not isinstance(system, Diagram):
        yield prefix.rstrip("/") or system.get_name(), system, context
        return
    for child, nested in _children(system):
        path = f"{prefix}{child.get_name()}"
        child_context = None if context is None else system.GetSubsystemContext(child, context)
        if nested:
            yield from _leaves(child, child_context, prefix=f"{path}/")
        else:
            yield path, child, child_context


def _autodiff_blockers(system) -> list[str]:
    """Paths of the leaf systems that do not support AutoDiffXd (empty if ``system`` does)."""
    return [path for path, leaf, _ in _leaves(system) if leaf.ToAutoDiffXdMaybe() is None]


def hyperperiod(periods) -> float:
    """The least common multiple of ``periods`` (seconds, read as fractions of ≤ 1e9)."""
    fractions = [Fraction(p).limit_denominator(10**9) for p in periods]
    if not fractions:
        raise ValueError("no periods")
    num, den = fractions[0].numerator, fractions[0].denominator
    for f in fractions[1:]:
        num = num * f.numerator // math.gcd(num, f.numerator)
        den = math.gcd(den, f.denominator)
    return num / den


def _update_periods(system) -> set[float]:
    """The periods of the discrete updates found in ``system``: each leaf's unique periodic
    discrete update, and a discrete ``MultibodyPlant``'s time step (its update is an
    unrestricted event, which Drake's attribute query does not report)."""
    periods = set()
    for _, leaf, _ in _leaves(system):
        if isinstance(leaf, MultibodyPlant):
            if leaf.time_step() > 0:
                periods.add(float(leaf.time_step()))
            continue
        attribute = leaf.GetUniquePeriodicDiscreteUpdateAttribute()
        if attribute is not None:
            periods.add(float(attribute.period_sec()))
    return periods


def _state_layout(system, context) -> list[tuple[str, int]]:
    """(leaf path, states) of the leaves that have continuous or discrete state, in the order
    of ``[continuous; discrete groups]`` (continuous first, then the groups, leaf by leaf)."""
    continuous, discrete = [], []
    for path, _, leaf_context in _leaves(system, context):
        nc = leaf_context.num_continuous_states()
        nd = sum(leaf_context.get_discrete_state(i).size()
                 for i in range(leaf_context.num_discrete_state_groups()))
        if nc:
            continuous.append((path, nc))
        if nd:
            discrete.append((path, nd))
    return continuous + discrete


# --- the state vector: [continuous; discrete group 0; group 1; ...] -----------------------

def _get_state(context) -> np.ndarray:
    parts = [context.get_continuous_state_vector().CopyToVector()]
    parts += [context.get_discrete_state(i).CopyToVector()
              for i in range(context.num_discrete_state_groups())]
    return np.concatenate(parts) if parts else np.zeros(0)


def _set_state(context, x) -> None:
    nc = context.num_continuous_states()
    if nc:
        context.SetContinuousState(x[:nc])
    k = nc
    for i in range(context.num_discrete_state_groups()):
        n = context.get_discrete_state(i).size()
        context.SetDiscreteState(i, x[k:k + n])
        k += n


# --- linearisation --------------------------------------------------------------------------

def linearize(system, context, *, name: str | None = None, method: str = "autodiff",
              fd_step: float = 1e-6, _convertible: bool = False) -> Linearization:
    """Linearises ``system`` about ``context`` (its own context: every connected or required
    input fixed), with no inputs and no outputs.

    ``method``: ``autodiff`` (Drake's ``FirstOrderTaylorApproximation`` where it applies,
    else the AutoDiffXd period map) or ``fd`` (the period map by central differences with
    relative step ``fd_step``). Raises :class:`LinearizeError` when it cannot.
    """
    name = name or system.get_name()
    if method not in ("autodiff", "fd"):
        raise ValueError(f"method must be 'autodiff' or 'fd', got {method!r}")
    layout = _state_layout(system, context)
    notes = []
    if method == "autodiff" and not _convertible:
        blockers = _autodiff_blockers(system)
        if blockers:
            raise LinearizeError(
                f"{name} cannot be linearised with AutoDiffXd: "
                f"{_list(blockers)} {'does' if len(blockers) == 1 else 'do'} not support "
                f"AutoDiffXd scalar conversion (a Python LeafSystem that is not a "
                f"TemplateSystem, or one with abstract state)")
    if context.num_abstract_states():
        owners = [path for path, _, leaf_context in _leaves(system, context)
                  if leaf_context.num_abstract_states()]
        notes.append(f"abstract state of {_list(owners)} held at its value")

    continuous_only = context.num_discrete_state_groups() == 0
    stateless = (continuous_only and context.num_continuous_states() == 0
                 and not context.num_abstract_states())
    simple = stateless or system.IsDifferentialEquationSystem() \
        or system.IsDifferenceEquationSystem()[0]
    if method == "autodiff" and simple:
        try:
            affine = FirstOrderTaylorApproximation(
                system, context, input_port_index=InputPortSelection.kNoInput,
                output_port_index=OutputPortSelection.kNoOutput)
        except _FAILURES as e:
            raise _AutoDiffFailed(f"{name}: {_one_line(e)}") from None
        A, period = np.array(affine.A()), float(affine.time_period())
        x0 = _get_state(context)
        f0 = np.asarray(affine.f0()) + A @ x0
        drift = f0 - (x0 if period > 0 else 0.0)
        return Linearization(name, A, period, "FirstOrderTaylorApproximation",
                             float(context.get_time()), layout, drift, notes)

    if continuous_only:
        A, drift = _continuous_jacobian(system, context, method, fd_step, name)
        label = "AutoDiffXd" if method == "autodiff" else "finite differences"
        return Linearization(name, A, 0.0, f"time derivatives by {label}",
                             float(context.get_time()), layout, drift, notes)

    periods = _update_periods(system)
    if not periods:
        raise LinearizeError(f"{name} has discrete state but no periodic discrete update "
                             f"that could be found (its period is unknown)")
    period = hyperperiod(periods)
    if len(periods) > 1:
        notes.append(f"update periods {', '.join(f'{p:g}' for p in sorted(periods))} s: "
                     f"linearised over their common period {period:g} s")
    if period / min(periods) > 2000:
        raise LinearizeError(f"{name}: the update periods {sorted(periods)} s have no common "
                             f"period short enough to linearise over ({period:g} s)")
    if method == "autodiff":
        A, drift = _period_map_autodiff(system, context, period, name)
        label = "AutoDiffXd period map"
    else:
        A, drift = _period_map_fd(system, context, period, fd_step, name)
        label = "finite-difference period map"
    return Linearization(name, A, period, label, float(context.get_time()), layout, drift,
                         notes)


def _end_time(t0: float, period: float) -> float:
    # Stop just before t0 + dt, so that the events due at t0 + dt (which a rounding of the
    # event time could put a hair before it) are not taken: exactly one period of updates.
    return t0 + period * (1.0 - 1e-9)


def _autodiff_copy(system, context, name: str):
    try:
        ad_system = system.ToAutoDiffXd()
        ad_context = ad_system.CreateDefaultContext()
        ad_context.SetTimeStateAndParametersFrom(context)
        ad_system.FixInputPortsFrom(system, context, ad_context)
    except _FAILURES as e:
        raise _AutoDiffFailed(f"{name}: cannot make its AutoDiffXd copy: {_one_line(e)}") \
            from None
    return ad_system, ad_context


def _period_map_autodiff(system, context, period: float, name: str):

    ad_system, ad_context = _autodiff_copy(system, context, name)
    x0 = _get_state(context)
    _set_state(ad_context, InitializeAutoDiff(x0).ravel())
    simulator = Simulator_[AutoDiffXd](ad_system, ad_context)
    try:
        simulator.Initialize(InitializeParams(suppress_initialization_events=True))
        simulator.AdvanceTo(_end_time(float(context.get_time()), period))
    except _FAILURES as e:
        raise _AutoDiffFailed(f"{name}: its AutoDiffXd copy failed to step: "
                              f"{_one_line(e)}") from None
    x1 = _get_state(ad_context)
    A = ExtractGradient(x1) if x1.size else np.zeros((0, 0))
    if A.shape != (x0.size, x0.size):  # a state that does not depend on x0 at all
        A = np.zeros((x0.size, x0.size))
    return A, ExtractValue(x1).ravel() - x0


def _period_map_fd(system, context, period: float, step: float, name: str):

    base = context.Clone()
    work = context.Clone()
    simulator = Simulator(system, work)
    t1 = _end_time(float(context.get_time()), period)
    params = InitializeParams(suppress_initialization_events=True)

    def advance(x):
        work.SetTimeStateAndParametersFrom(base)
        _set_state(work, x)
        try:
            simulator.Initialize(params)
            simulator.AdvanceTo(t1)
        except _FAILURES as e:
            raise LinearizeError(f"{name}: a step of it failed: {_one_line(e)}") from None
        return _get_state(work)

    x0 = _get_state(base)
    A = np.zeros((x0.size, x0.size))
    for i in range(x0.size):
        h = step * max(1.0, abs(x0[i]))
        e = np.zeros(x0.size)
        e[i] = h
        A[:, i] = (advance(x0 + e) - advance(x0 - e)) / (2 * h)
    return A, advance(x0) - x0


def _continuous_jacobian(system, context, method: str, step: float, name: str):
    x0 = context.get_continuous_state_vector().CopyToVector()
    if method == "autodiff":
        ad_system, ad_context = _autodiff_copy(system, context, name)
        ad_context.SetContinuousState(InitializeAutoDiff(x0).ravel())
        try:
            xdot = ad_system.EvalTimeDerivatives(ad_context).CopyToVector()
        except _FAILURES as e:
            raise _AutoDiffFailed(f"{name}: its AutoDiffXd copy failed to evaluate its time "
                                  f"derivatives: {_one_line(e)}") from None
        return ExtractGradient(xdot), ExtractValue(xdot).ravel()
    work = context.Clone()

    def f(x):
        work.SetContinuousState(x)
        try:
            return system.EvalTimeDerivatives(work).CopyToVector()
        except _FAILURES as e:
            raise LinearizeError(f"{name}: its time derivatives failed: {_one_line(e)}") \
                from None

    A = np.zeros((x0.size, x0.size))
    for i in range(x0.size):
        h = step * max(1.0, abs(x0[i]))
        e = np.zeros(x0.size)
        e[i] = h
        A[:, i] = (f(x0 + e) - f(x0 - e)) / (2 * h)
    return A, f(x0)


def subsystem_context(system, root_context):
    """A fresh context of ``system`` with its state, parameters and time from
    ``root_context`` and each input port that has a value there fixed at that value.

    Returns ``(context, abstract_inputs)``: the names of the abstract-valued inputs fixed."""
    inside = system.GetMyContextFromRoot(root_context)
    fresh = system.CreateDefaultContext()
    fresh.SetTimeStateAndParametersFrom(inside)
    abstract = []
    for i in range(system.num_input_ports()):
        port = system.get_input_port(i)
        if not port.HasValue(inside):
            continue
        if port.get_data_type() == PortDataType.kVectorValued:
            port.FixValue(fresh, port.Eval(inside))
        else:
            port.FixValue(fresh, port.EvalAbstract(inside))
            abstract.append(port.get_name())
    return fresh, abstract


def linearize_at(built, *, system: str | None = None, at: float = 0.0, method: str = "auto",
                 progress=None, prepare=None) -> Linearization:
    """Simulates ``built`` (a :class:`~assistive_drake.build.BuiltDiagram`) to ``at`` seconds
    and linearises its closed loop, or the subsystem named ``system`` with its inputs fixed
    at their values there. ``at`` = 0: after ``Simulator.Initialize()`` and the updates due
    at t = 0 (see the module's docstring).

    ``method``: ``autodiff``, ``fd`` or ``auto``: AutoDiffXd where it works; otherwise the
    closed loop is linearised by finite differences (with a note saying why), and a subsystem
    that is not AutoDiffXd-convertible is refused (:class:`LinearizeError`, naming the
    systems). ``progress``: a callable ``(t_now, t_final)`` called while simulating.
    ``prepare``: a callable given the root context before ``Simulator.Initialize()`` (e.g.
    to set a parameter).
    """

    if method not in ("auto", "autodiff", "fd"):
        raise ValueError(f"method must be 'auto', 'autodiff' or 'fd', got {method!r}")
    diagram = built.diagram
    target, path = (diagram, diagram.get_name()) if system is None else \
        find_subsystem(diagram, system)
    context = built.create_context()
    if prepare is not None:
        prepare(context)
    simulator = Simulator(diagram, context)
    simulator.set_target_realtime_rate(0.0)
    simulator.Initialize()
    if at == 0:
        # The updates due at t = 0 too: the first update of a system that starts on its
        # first sample (the momentum observer: s = p, r = 0) is a reset, not its law, and
        # the period map from the state after Initialize() alone would be that reset.
        simulator.AdvanceTo(0.0)
    chunk = max(at / 100.0, 1e-3)
    t = 0.0
    while t < at - 1e-12:
        t = min(at, t + chunk)
        simulator.AdvanceTo(t)
        if progress is not None:
            progress(t, at)
    abstract_inputs = []
    own = context
    if system is not None:
        own, abstract_inputs = subsystem_context(target, context)
    notes = []
    if abstract_inputs:
        notes.append(f"abstract input{'s' if len(abstract_inputs) > 1 else ''} "
                     f"{_list(abstract_inputs)} of {path} held at "
                     f"{'their values' if len(abstract_inputs) > 1 else 'its value'}")
    if method == "auto":
        blockers = _autodiff_blockers(target)
        verb = "does" if len(blockers) == 1 else "do"
        if blockers and system is not None:
            raise LinearizeError(
                f"{path} cannot be linearised: {_list(blockers)} {verb} not support "
                f"AutoDiffXd scalar conversion (try --method fd)")
        if blockers:
            result = linearize(target, own, name=path, method="fd")
            result.notes[:0] = [f"the closed loop is not AutoDiffXd-convertible "
                                f"({_list(blockers)} {verb} not support AutoDiffXd): "
                                f"linearised by finite differences instead"] + notes
            return result
        try:
            result = linearize(target, own, name=path, method="autodiff", _convertible=True)
        except _AutoDiffFailed as e:
            result = linearize(target, own, name=path, method="fd")
            notes.append(f"{e}: linearised by finite differences instead")
        result.notes[:0] = notes
        return result
    try:
        result = linearize(target, own, name=path, method=method)
    except _AutoDiffFailed as e:
        hint = ""
        if abstract_inputs:
            parent = path.rsplit("/", 1)[0] if "/" in path else ""
            hint = (f"; its abstract input{'s' if len(abstract_inputs) > 1 else ''} "
                    f"{_list(abstract_inputs)} cannot be fixed for AutoDiffXd: linearise "
                    + (f"the diagram that contains it (--system {parent})" if parent
                       else "the closed loop"))
        raise LinearizeError(f"{e}{hint}") from None
    result.notes[:0] = notes
    return result


class _AutoDiffFailed(LinearizeError):
    """The AutoDiffXd copy of a convertible system could not be made or stepped."""


def _list(names, limit: int = 6) -> str:
    names = list(names)
    if len(names) > limit:
        return ", ".join(names[:limit]) + f" and {len(names) - limit} more"
    return ", ".join(names)


def _one_line(e: Exception) -> str:
    return " ".join(str(e).split())[:400].rstrip(".")


def report_lines(result: Linearization) -> list[str]:
    """What ``assistive-drake linearize`` prints of ``result``: its notes, the model (states,
    time kind, method), how far from rest it is, the pole table and the pole count."""
    lines = [f"note: {note}" for note in result.notes]
    n = result.A.shape[0]
    kind = f"discrete, dt = {result.period:g} s" if result.discrete else "continuous"
    owners = f" ({', '.join(f'{p} {k}' for p, k in result.states)})" if n else ""
    lines.append(f"{result.name} at t = {result.time:g} s: {n} states{owners}; {kind}; "
                 f"{result.method}")
    if result.residual > 1e-6:
        what = "|x(t+dt) - x(t)|" if result.discrete else "|dx/dt|"
        worst = result.state_name(int(np.argmax(np.abs(result.drift))))
        lines.append(f"note: not at rest there (max {what} = {result.residual:.3g}, in "
                     f"{worst}): the poles are those of the local linearisation")
    modes = pole_modes(result.poles, result.period)
    lines.append(format_pole_table(modes, result.period))
    integrators = sum(m.integrator for m in modes)
    unstable = sum(not m.stable and not m.integrator for m in modes)
    lines.append(f"{len(modes)} poles: {len(modes) - integrators - unstable} stable, "
                 f"{integrators} integrator{'' if integrators == 1 else 's'}, "
                 f"{unstable} unstable")
    return lines
