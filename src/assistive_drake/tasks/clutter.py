"""Several candidate objects on the table, placed from the trial's seed (issue 28's clutter).

The goal is ambiguous from the hand's position only when the objects stand close together
across the hand's way: the objects stand in a row across the approach from the arm's base
(the hand, which the participant steers parallel to the table, could reach each of them
from its start), in an order and with spacings drawn from the seed. The participant goes for
one of them (``task.object``); the others are there to be mistaken for it.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the real field types.
import dataclasses
import itertools
import math
import typing

import numpy as np
from pydrake.multibody.parsing import LoadModelDirectivesFromString

from ..validation import ScenarioError, check_number, check_numbers

__all__ = ["ClutterConfig", "ClutterObject", "clutter_directives", "clutter_layout", "min_spacing"]

#: The placement's random stream (a trial's seed picks the layout: ``(seed, STREAM)``).
STREAM = 28


@dataclasses.dataclass(frozen=True)
class ClutterObject:
    name: str = ""
    """The model instance's name (``task.object`` names one of them)."""
    file: str = ""
    """Its model, e.g. ``package://assistive_drake/bottle.sdf``."""
    link: str = ""
    """Its (free) body, e.g. ``bottle_link``."""


@dataclasses.dataclass(frozen=True)
class ClutterConfig:
    """A row of objects on the table across the hand's approach, drawn from the seed."""
    objects: typing.List[ClutterObject] = dataclasses.field(default_factory=list)
    """The candidates (empty: no clutter, the directives' objects only)."""
    base_frame: str = "table::top_center"
    """The frame the row is placed in (its x-y plane is the table top)."""
    center: typing.List[float] = dataclasses.field(default_factory=lambda: [-0.15, 0.25])
    """The row's centre in ``base_frame``, m (default: where the drinking scene's bottle
    stands, so the arm reaches it from the drinking task's start)."""
    direction: typing.List[float] = dataclasses.field(default_factory=lambda: [0.949, 0.316])
    """The row's direction in ``base_frame`` (default: across the approach from the arm's
    base at (0.10, −0.50) to the centre)."""
    spacing_m: typing.List[float] = dataclasses.field(default_factory=lambda: [0.12, 0.17])
    """Neighbouring centres are this far apart, drawn uniformly, m. The open hand's fingers
    stand 4.8 cm either side of the TCP (``hand5.sdf``): around a bottle, 12 cm from a cup
    (radius 4 cm), they clear it by about 2 cm — close together, a lateral error of a few
    cm pushes the neighbour (our choice: "some close together", issue 28)."""
    depth_jitter_m: float = 0.02
    """Each object stands up to this far before or behind the row (uniform), m."""

    @property
    def names(self) -> list[str]:
        return [o.name for o in self.objects]

    def check(self, where: str, key: str) -> None:
        if not self.objects:
            return
        names = self.names
        for i, o in enumerate(self.objects):
            for field in ("name", "file", "link"):
                if not getattr(o, field):
                    raise ScenarioError(f"{where}: {key}.objects[{i}].{field}: expected a "
                                        f"non-empty string")
        if len(set(names)) != len(names):
            raise ScenarioError(f"{where}: {key}.objects: names repeat: {', '.join(names)}")
        check_numbers(where, f"{key}.center", self.center, 2, low=-2.0, high=2.0)
        check_numbers(where, f"{key}.direction", self.direction, 2, low=-1.0, high=1.0)
        if math.hypot(*self.direction) < 1e-6:
            raise ScenarioError(f"{where}: {key}.direction: expected a non-zero direction")
        check_numbers(where, f"{key}.spacing_m", self.spacing_m, 2, low=0.05, high=0.5)
        if self.spacing_m[0] > self.spacing_m[1]:
            raise ScenarioError(f"{where}: {key}.spacing_m: expected [low, high] with low ≤ "
                                f"high, got {self.spacing_m}")
        check_number(where, f"{key}.depth_jitter_m", self.depth_jitter_m, low=0.0, high=0.1)


def clutter_layout(config: ClutterConfig, seed: int) -> dict[str, np.ndarray]:
    """Each object's (x, y) in ``config.base_frame`` for trial ``seed``: the order along the
    row is a permutation drawn from the seed, the gaps and depths are uniform draws."""
    rng = np.random.default_rng((int(seed), STREAM))
    n = len(config.objects)
    order = rng.permutation(n)
    gaps = rng.uniform(*config.spacing_m, size=max(n - 1, 0))
    depth = rng.uniform(-config.depth_jitter_m, config.depth_jitter_m, size=n)
    along = np.concatenate([[0.0], np.cumsum(gaps)])
    along -= along.mean()
    u = np.asarray(config.direction, dtype=float)
    u /= np.linalg.norm(u)
    v = np.array([-u[1], u[0]])
    c = np.asarray(config.center, dtype=float)
    return {config.objects[k].name: c + along[slot] * u + depth[slot] * v
            for slot, k in enumerate(order)}


def clutter_directives(config: ClutterConfig, seed: int) -> list:
    """Model directives adding the objects where :func:`clutter_layout` puts them."""
    layout = clutter_layout(config, seed)
    lines = ["directives:"]
    for o in config.objects:
        x, y = layout[o.name]
        lines += ["- add_model:", f"    name: {o.name}", f"    file: {o.file}",
                  "    default_free_body_pose:", f"      {o.link}:",
                  f"        base_frame: {config.base_frame}",
                  f"        translation: [{x:.6f}, {y:.6f}, 0.0]"]
    return list(LoadModelDirectivesFromString("\n".join(lines)).directives)


def min_spacing(layout: dict[str, np.ndarray]) -> float:
    """The smallest distance between two objects' centres of a layout, m."""
    return min((float(np.linalg.norm(a - b))
                for a, b in itertools.combinations(layout.values(), 2)), default=math.inf)
