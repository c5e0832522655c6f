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

__all__ = ["INTEGRATOR_TOLERANCE", "PoleMode", "format_pole_table", "plot_poles", "pole_modes"]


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


def pole_modes(poles, period: float = 0.0) -> list[PoleMode]:
    """Modes of ``poles`` (z if ``period`` > 0, else s), sorted by natural frequency, then by
    the imaginary part (so conjugate pairs sit together, negative part first). A pole with
    |s| < :data:`INTEGRATOR_TOLERANCE` counts as an integrator (f_n = 0, ζ undefined): it
    hides the rounding of a numerical linearisation."""
    poles = np.asarray(poles, dtype=complex).ravel()
    modes = []
    for p in poles:
        if period > 0:
            z = complex(p)
            if abs(z) == 0.0:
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
    Continuous: the s-plane."""
    poles = np.asarray(poles, dtype=complex).ravel()
    discrete = period > 0
    fig = Figure(figsize=(11, 5) if discrete else (6, 5), layout="constrained")
    axes = fig.subplots(1, 2) if discrete else [fig.subplots(1, 1)]
    if discrete:
        ax = axes[0]
        theta = np.linspace(0, 2 * np.pi, 400)
        ax.plot(np.cos(theta), np.sin(theta), color="0.5", lw=1, label="unit circle")
        stable = np.abs(poles) < 1
        ax.plot(poles.real[stable], poles.imag[stable], "x", color="tab:blue", ms=7,
                label="|z| < 1")
        if (~stable).any():
            ax.plot(poles.real[~stable], poles.imag[~stable], "x", color="tab:red", ms=8,
                    label="|z| ≥ 1")
        ax.set_aspect("equal")
        r = max(1.1, 1.05 * float(np.max(np.abs(poles), initial=0.0)))
        ax.set_xlim(-r, r)
        ax.set_ylim(-r, r)
        ax.set_xlabel("Re z")
        ax.set_ylabel("Im z")
        ax.set_title(f"z-plane (dt = {period:g} s)")
        ax.legend(loc="lower left", fontsize="small")
        nonzero = poles[np.abs(poles) > 0]
        s = np.log(nonzero) / period
        ax_s = axes[1]
        ax_s.set_title("equivalent continuous poles s = ln(z)/dt")
    else:
        s = poles
        ax_s = axes[0]
        ax_s.set_title("s-plane")
    ax_s.axvline(0.0, color="0.5", lw=1)
    ax_s.axhline(0.0, color="0.8", lw=0.8)
    stable = s.real < 0
    ax_s.plot(s.real[stable], s.imag[stable] / (2 * np.pi), "x", color="tab:blue", ms=7)
    if (~stable).any():
        ax_s.plot(s.real[~stable], s.imag[~stable] / (2 * np.pi), "x", color="tab:red", ms=8)
    if s.size and np.any(s.real < 0):
        ax_s.set_xscale("symlog", linthresh=1.0)
    ax_s.set_xlabel("Re s [1/s]")
    ax_s.set_ylabel("Im s / 2π [Hz]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    return fig
