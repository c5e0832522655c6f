"""``assistive-drake calibrate``: calibrate the Kalman decoder and the trigger on the simulated
participant (open-loop center-out, then closed loop with error attenuation) and save them.

    assistive-drake calibrate --dims 2|3 [--out FILE|DIR] [--seed N]

``--out`` names the file (``.npz``, its folder must exist) or an existing folder (or one
written with a trailing ``/``), in which the file is ``decoder_<dims>d.npz``. The file
(``.npz``, see :mod:`assistive_drake.hmi.decoder_file`) holds A, H, W, Q, c, the bin
width, the LDA trigger, and as metadata the participant it was calibrated on, so a scenario
can load both with :func:`assistive_drake.hmi.load_decoder`.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from ..experiments.calibration import calibrate_and_save
from ..hmi import CalibrationParams, SimulatedParticipantParams
from ..typed_yaml import replace_nested
from ..validation import number_argument

__all__ = ["decoder_path", "register"]

_COUNT = number_argument(int, low=0)
_POSITIVE_COUNT = number_argument(int, low=1)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "calibrate", help="calibrate the BCI decoder on the simulated participant and save it",
        description="Run the open-loop center-out-and-back calibration (Vogel et al. 2015, "
                    "§5.1) and the closed-loop phase with error attenuation (α 0 → 1, §5.2) "
                    "on the simulated participant, kinematically; fit the Kalman velocity "
                    "decoder and the LDA trigger; score them on a held-out session; save "
                    "them to FILE (.npz).")
    p.add_argument("--dims", type=int, choices=(2, 3), default=2,
                   help="2: four targets in a plane; 3: and one above the center (default 2)")
    p.add_argument("--out", default=None, metavar="FILE|DIR",
                   help="decoder file to write (.npz), or an existing folder to write "
                        "decoder_<dims>d.npz in (default: out/decoder_<dims>d.npz)")
    p.add_argument("--seed", type=_COUNT, default=0,
                   help="seed of the target orders (default 0)")
    p.add_argument("--participant-seed", type=_COUNT, default=None,
                   help="seed of the participant's neurons (default: the default participant)")
    p.add_argument("--units", type=_COUNT, default=None,
                   help="well-tuned units of the participant (default 15)")
    p.add_argument("--blocks", type=_POSITIVE_COUNT, default=None,
                   help="repetitions of the open-loop listing (default 8)")
    p.add_argument("--runs", type=_COUNT, default=None,
                   help="closed-loop runs, each followed by a refit (default 4; 0: open loop "
                        "only)")
    p.add_argument("--trials", type=_POSITIVE_COUNT, default=None,
                   help="out-and-back trials per closed-loop run (default 8)")
    p.add_argument("--no-evaluate", action="store_true",
                   help="skip the held-out evaluation session")
    p.set_defaults(handler=_run)


def decoder_path(out: str | None, dims: int) -> Path:
    """Where ``--out`` says to write the decoder of ``dims`` dimensions.

    None: ``out/decoder_<dims>d.npz`` (its folder is created). An existing folder, or a path
    ending in ``/``: ``decoder_<dims>d.npz`` in it. Otherwise the file as given. Raises
    ValueError (one line) if that file's folder does not exist or its suffix is not ``.npz``.
    """
    name = f"decoder_{dims}d.npz"
    if out is None:
        return Path("out") / name
    text = str(out)
    as_folder = text.endswith(("/", os.sep)) or Path(text).is_dir()
    path = Path(text) / name if as_folder else Path(text)
    if not path.parent.is_dir():
        raise ValueError(f"--out {text}: folder {path.parent} does not exist")
    if path.suffix != ".npz":
        raise ValueError(f"--out {text}: expected a .npz file or an existing folder")
    return path


def _run(args) -> int:
    chosen = {"open_loop.blocks": args.blocks, "closed_loop_runs": args.runs,
              "closed_loop.trials": args.trials}
    params = replace_nested(CalibrationParams(dims=args.dims),
                            {k: v for k, v in chosen.items() if v is not None})
    chosen = {"population.seed": args.participant_seed, "population.n_tuned": args.units}
    participant = replace_nested(SimulatedParticipantParams(),
                                 {k: v for k, v in chosen.items() if v is not None})
    try:
        out = decoder_path(args.out, args.dims)
        calibrate_and_save(params, participant, out, seed=args.seed,
                           held_out=not args.no_evaluate)
    except ValueError as e:
        print(f"error: {str(e).splitlines()[0]}", file=sys.stderr)
        return 2
    return 0
