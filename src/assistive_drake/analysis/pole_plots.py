"""Poles of a linearised system: natural frequencies, damping ratios, a table and a pole map.

A discrete pole z of a map with period dt has the equivalent continuous pole s = ln(z)/dt
(principal branch: a pole on the negative real axis maps to Im s = π/dt, the Nyquist
frequency; z = 0, a dead-beat mode, maps to Re s = −∞). For a continuous pole s the natural
frequency is ω_n = |s| (reported in Hz, ω_n/2π) and the damping ratio ζ = −Re(s)/|s|
(1: critically damped or overdamped real pole, 0: undamped, < 0: unstable; an integrator
s = 0 has neither).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from matplotlib.figure import Figure

__all__ = ["DEADBEAT_TOLERANCE", "INTEGRATOR_TOLERANCE", "PoleMode", "format_pole_table", "plot_poles", "pole_modes"]


@dataclasses.dataclass(frozen=True)
class PoleMode:
    """One pole and what it means."""
    s: complex
    """Continuous pole, 1/s (for a discrete system: ln(z)/dt; −inf for z = 0)."""
    z: complex | None
    """Discrete pole (None for a continuous system)."""
    natural_frequency_hz: float
    """|s|/2π (nan for a dead-beat pole z = 0)."""
    damping_ratio: float
    """−Re(s)/|s| (nan where |s| = 0 or s is infinite)."""

    @property
    def integrator(self) -> bool:
        return self.natural_frequency_hz == 0.0

    @property
    def stable(self) -> bool:
        """Asymptotically stable (an integrator is not)."""
        if self.integrator:
            return False
        if self.z is not None:
            return abs(self.z) < 1.0
        return self.s.real < 0.0


#: |s| below this (1/s; a time constant over a day) is an integrator: f_n = 0, no ζ.
INTEGRATOR_TOLERANCE = 1e-5
#: |z| below this is a dead-beat pole z = 0 (what is left of it after rounding).
DEADBEAT_TOLERANCE = 1e-9


def pole_modes(poles, period: float = 0.0) -> list[PoleMode]:
    """Modes of ``poles`` (z if ``period`` > 0, else s), sorted by natural frequency, then by
    the imaginary part (so conjugate pairs sit together, negative part first). A pole with
    |s| < :data:`INTEGRATOR_TOLERANCE` counts as an integrator (f_n = 0, ζ undefined), one
    with |z| < :data:`DEADBEAT_TOLERANCE` as dead-beat (s = −∞): they hide the rounding of a
    numerical linearisation."""
    poles = np.asarray(poles, dtype=complex).ravel()
    modes = []
    for p in poles:
        if period > 0:
            z = complex(p)
            if abs(z) < DEADBEAT_TOLERANCE:
                modes.append(PoleMode(s=complex(-np.inf, 0.0), z=z,
                                      natural_frequency_hz=float("nan"),
                                      damping_ratio=float("nan")))
                continue
            s = complex(np.log(z)) / period
        else:
            z, s = None, complex(p)
        w = abs(s)
        if w < INTEGRATOR_TOLERANCE:
            modes.append(PoleMode(s=s, z=z, natural_frequency_hz=0.0,
                                  damping_ratio=float("nan")))
            continue
        modes.append(PoleMode(s=s, z=z, natural_frequency_hz=w / (2 * np.pi),
                              damping_ratio=-s.real / w))

    def key(m: PoleMode):
        f = m.natural_frequency_hz
        return (np.inf if np.isnan(f) else f, m.s.imag if np.isfinite(m.s.real) else 0.0)
    return sorted(modes, key=key)


def _complex(c: complex, digits: int) -> str:
    if not np.isfinite(c.real):
        return f"{'-inf' if c.real < 0 else 'inf':>{digits + 7}s}"
    return f"{c.real:+.{digits}e}{c.imag:+.{digits}e}j"


def format_pole_table(modes: list[PoleMode], period: float = 0.0) -> str:
    """The modes as a text table: (z,) s, natural frequency in Hz, damping ratio, |z|."""
    discrete = period > 0
    head = (f"{'#':>4s}  " + (f"{'z':>29s}  {'|z|':>10s}  " if discrete else "")
            + f"{'s [1/s]':>29s}  {'f_n [Hz]':>11s}  {'zeta':>8s}")
    lines = [head, "-" * len(head)]
    for i, m in enumerate(modes):
        row = f"{i + 1:>4d}  "
        if discrete:
            row += f"{_complex(m.z, 6):>29s}  {abs(m.z):>10.7f}  "
        f = "" if np.isnan(m.natural_frequency_hz) else f"{m.natural_frequency_hz:.5g}"
        zeta = "" if np.isnan(m.damping_ratio) else f"{m.damping_ratio:.4f}"
        row += f"{_complex(m.s, 6):>29s}  {f:>11s}  {zeta:>8s}"
        if m.integrator:
            row += "  integrator"
        elif not m.stable:
            row += "  unstable"
        lines.append(row)
    return "\n".join(lines)


def plot_poles(poles, period: float = 0.0, title: str = "") -> Figure:
    """Pole map. Discrete (``period`` > 0): the z-plane with the unit circle, beside it the
    equivalent continuous poles s = ln(z)/dt (dead-beat poles z = 0 left out there).
    Continuous: the s-plane. Stable poles blue, integrators grey, unstable red (as
    :func:`pole_modes` classes them)."""
    modes = pole_modes(poles, period)
    discrete = period > 0
    fig = Figure(figsize=(11, 5) if discrete else (6, 5), layout="constrained")
    axes = fig.subplots(1, 2) if discrete else [fig.subplots(1, 1)]
    classes = (("stable", "tab:blue", lambda m: m.stable),
               ("integrator", "0.35", lambda m: m.integrator),
               ("unstable", "tab:red", lambda m: not m.stable and not m.integrator))
    if discrete:
        ax = axes[0]
        theta = np.linspace(0, 2 * np.pi, 400)
        ax.plot(np.cos(theta), np.sin(theta), color="0.6", lw=1, label="unit circle")
        for label, color, member in classes:
            z = np.array([m.z for m in modes if member(m)], dtype=complex)
            if z.size:
                ax.plot(z.real, z.imag, "x", color=color, ms=7, label=label)
        r = max(1.1, 1.05 * max((abs(m.z) for m in modes), default=0.0))
        ax.set_aspect("equal")
        ax.set_xlim(-r, r)
        ax.set_ylim(-r, r)
        ax.set_xlabel("Re z")
        ax.set_ylabel("Im z")
        ax.set_title(f"z-plane (dt = {period:g} s)")
        ax.legend(loc="lower left", fontsize="small")
        ax_s = axes[1]
        ax_s.set_title("equivalent continuous poles s = ln(z)/dt")
    else:
        ax_s = axes[0]
        ax_s.set_title("s-plane")
    ax_s.axvline(0.0, color="0.6", lw=1)
    ax_s.axhline(0.0, color="0.8", lw=0.8)
    finite = [m for m in modes if np.isfinite(m.s.real)]
    for label, color, member in classes:
        s = np.array([m.s for m in finite if member(m)], dtype=complex)
        if s.size:
            ax_s.plot(s.real, s.imag / (2 * np.pi), "x", color=color, ms=7, label=label)
    if any(m.s.real < -1.0 for m in finite):
        ax_s.set_xscale("symlog", linthresh=1.0)
    ax_s.set_xlabel("Re s [1/s]")
    ax_s.set_ylabel("Im s / 2π [Hz]")
    if not discrete and finite:
        ax_s.legend(loc="lower left", fontsize="small")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    return fig
