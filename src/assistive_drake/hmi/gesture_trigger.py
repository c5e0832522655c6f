"""Hand-gesture recognition that triggers the interaction (Mobi paper §2.1): an HMI whose
input is a pose estimator's body keypoints."""

# No `from __future__ import annotations`: yaml_load_typed reads GestureParams' real types.

import dataclasses
import typing

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from ..perception.simulated_pose_estimator import KEYPOINTS
from ..validation import ScenarioError, check_number

__all__ = ["GESTURES", "GestureParams", "GestureTrigger", "KEYPOINTS", "feature_vector",
           "similarities"]
_K = {name: i for i, name in enumerate(KEYPOINTS)}

#: The 14 features: "a is above b" (smaller image row), 7 per side (right first).
_RELATIONS = tuple(
    (f"{side}_{a}", b if b in ("nose", "neck") else f"{side}_{b}")
    for side in ("right", "left")
    for a, b in (("wrist", "shoulder"), ("elbow", "shoulder"), ("wrist", "nose"),
                 ("wrist", "neck"), ("elbow", "neck"), ("wrist", "eye"), ("elbow", "nose")))

_RAISED = [1, 1, 1, 1, 1, 1, -1]  # wrist and elbow up, the elbow below the nose
_DOWN = [-1] * 7
#: Defined gestures: their feature vectors (±1 each, right side's 7 then the left's).
GESTURES = {
    "arms_down": np.array(_DOWN + _DOWN),
    "raise_right_hand": np.array(_RAISED + _DOWN),
    "raise_left_hand": np.array(_DOWN + _RAISED),
    "raise_both_hands": np.array(_RAISED + _RAISED),
}
_NAMES = tuple(GESTURES)


@dataclasses.dataclass(frozen=True)
class GestureParams:
    """Parameters of :class:`GestureTrigger`."""
    similarity_threshold: int = 10
    """A gesture is recognised in a frame if its similarity (−14..14) reaches this."""
    confidence_threshold: float = 0.3
    """Keypoints less confident than this are missing (their features are 0)."""
    vote_frames: int = 15
    """Frames in the voting list."""
    min_votes: int = 10
    """Votes the winning gesture needs among them (the score)."""
    trigger_gestures: typing.List[str] = dataclasses.field(
        default_factory=lambda: ["raise_right_hand", "raise_left_hand", "raise_both_hands"])
    """Gestures that call for help: a hand above the shoulder."""
    period: float = 1.0 / 30.0
    """Frame period, s."""

    def check(self, where: str, key: str) -> None:
        check_number(where, f"{key}.similarity_threshold", self.similarity_threshold,
                     low=-14, high=14)
        check_number(where, f"{key}.confidence_threshold", self.confidence_threshold,
                     low=0.0, high=1.0)
        check_number(where, f"{key}.vote_frames", self.vote_frames, low=1, high=300)
        check_number(where, f"{key}.min_votes", self.min_votes, low=1, high=self.vote_frames)
        for i, name in enumerate(self.trigger_gestures):
            if name not in GESTURES:
                raise ScenarioError(f"{where}: {key}.trigger_gestures[{i}]: expected one of "
                                    f"{', '.join(GESTURES)}, got {name!r}")
        check_number(where, f"{key}.period", self.period, low=0.0, low_open=True)


def feature_vector(keypoints: np.ndarray, confidence_threshold: float = 0.3) -> np.ndarray:
    """The 14 ternary features of a frame: +1 if a is above b in the image, −1 if not, 0 if
    either keypoint is missing (or not finite). ``keypoints``: (12, 3) rows [u, v, c]."""
    kp = np.asarray(keypoints, dtype=float).reshape(len(KEYPOINTS), 3)
    features = np.zeros(len(_RELATIONS))
    for i, (a, b) in enumerate(_RELATIONS):
        pa, pb = kp[_K[a]], kp[_K[b]]
        if not (np.all(np.isfinite(pa)) and np.all(np.isfinite(pb))
                and pa[2] >= confidence_threshold and pb[2] >= confidence_threshold):
            continue
        features[i] = 1.0 if pa[1] < pb[1] else -1.0
    return features


def similarities(features: np.ndarray) -> np.ndarray:
    """Similarity to each defined gesture: Σ over the features of +1 (same), −1 (different),
    0 (missing in the frame): in [−14, 14] (Mobi §2.1)."""
    return np.array([float(features @ GESTURES[name]) for name in _NAMES])


class GestureTrigger(LeafSystem):
    """Recognises a defined gesture from body keypoints and triggers on "hand above shoulder".

    .. pydrake_system::

        name: GestureTrigger
        input_ports:
        - keypoints
        output_ports:
        - gesture
        - similarity
        - trigger

    Mobi (Weng et al. 2022, §2.1): every frame the keypoints (OpenPose's; here
    :class:`~assistive_drake.perception.SimulatedPoseEstimator`'s) give a feature vector of
    14 relations (wrist or elbow above shoulder, nose, neck or eye, per side), each ±1, or 0
    when a keypoint is missing.
    Its similarity to each defined gesture is the number of equal minus different features
    (missing ones count 0): −14..14. The frame's gesture is the most similar one if that
    similarity reaches ``similarity_threshold``, else undefined. The last ``vote_frames``
    results vote; once the list is full the gesture with most votes is the result if it has
    ``min_votes`` (its score), else undefined. ``gesture`` is its index in :data:`GESTURES`
    (−1: undefined); ``similarity`` the frame's similarities; ``trigger`` becomes 1 — and
    stays 1 — when the voted gesture is one of ``trigger_gestures`` (the raised hand).
    """

    def __init__(self, params: GestureParams | None = None):
        super().__init__()
        self._params = params = params or GestureParams()
        params.check("GestureTrigger", "params")
        self._triggers = {_NAMES.index(n) for n in params.trigger_gestures}
        n, g = params.vote_frames, len(_NAMES)
        self._keypoints = self.DeclareVectorInputPort(name="keypoints", size=3 * len(KEYPOINTS))
        # State: [gesture, trigger, count, similarities (g), votes (n)].
        self._g, self._n = g, n
        self._index = self.DeclareDiscreteState(
            vector=np.r_[-1.0, 0.0, 0.0, np.zeros(g), -np.ones(n)])
        self._gesture = self.DeclareVectorOutputPort(
            name="gesture", size=1, calc=self._make_calc(slice(0, 1)),
            prerequisites_of_calc={self.xd_ticket()})
        self._similarity = self.DeclareVectorOutputPort(
            name="similarity", size=g, calc=self._make_calc(slice(3, 3 + g)),
            prerequisites_of_calc={self.xd_ticket()})
        self._trigger = self.DeclareVectorOutputPort(
            name="trigger", size=1, calc=self._make_calc(slice(1, 2)),
            prerequisites_of_calc={self.xd_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=params.period, offset_sec=0.0,
                                                update=self._update)

    @staticmethod
    def gesture_names() -> tuple:
        return _NAMES

    def get_input_port_keypoints(self):
        return self._keypoints

    def get_output_port_gesture(self):
        return self._gesture

    def get_output_port_similarity(self):
        return self._similarity

    def get_output_port_trigger(self):
        return self._trigger

    def _make_calc(self, part):
        def calc(context, output: BasicVector):
            output.SetFromVector(context.get_discrete_state(self._index).value()[part])
        return calc

    def _update(self, context, discrete_state):
        p = self._params
        state = context.get_discrete_state(self._index).value().copy()
        g, n = self._g, self._n
        sims = similarities(feature_vector(self._keypoints.Eval(context),
                                           p.confidence_threshold))
        best = int(np.argmax(sims))
        recognised = best if sims[best] >= p.similarity_threshold else -1
        votes = state[3 + g:]
        votes[1:] = votes[:-1].copy()
        votes[0] = recognised
        count = min(n, state[2] + 1)
        voted = -1
        if count >= n:
            tally = np.bincount(votes[votes >= 0].astype(int), minlength=g)
            if tally.max() >= p.min_votes:
                voted = int(np.argmax(tally))
        state[0], state[2], state[3:3 + g], state[3 + g:] = voted, count, sims, votes
        if voted in self._triggers:
            state[1] = 1.0
        discrete_state.get_mutable_vector(self._index).SetFromVector(state)
