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

import dataclasses
import os
import sys
from pathlib import Path

import numpy as np

from ..experiments.calibration import calibrate, evaluate
from ..hmi import CalibrationParams, SimulatedParticipantParams, save_decoder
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
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    try:
        result = calibrate(params, participant, seed=args.seed)
        metadata = {"participant": participant, "calibration": params, "seed": args.seed,
                    "history": result.history,
                    "open_loop_s": float(result.open_loop.t[-1])}
        print(f"open loop: {result.open_loop.t[-1]:.0f} s, {result.open_loop.bins} bins "
              f"({len(result.open_loop['spike_counts'][0])} channels)")
        for h in result.history:
            print(f"closed loop run {h['run'] + 1}: alpha {h['alpha'][0]:.2f} -> "
                  f"{h['alpha'][1]:.2f}, acquired {h['acquired']}/{h['trials']}, "
                  f"correlation {_fmt(h['correlation'])}")
        if not args.no_evaluate:
            held_out = evaluate(result.decoder, result.trigger, participant, dims=args.dims,
                                layout=params.layout,
                                open_loop=dataclasses.replace(params.open_loop))
            score = held_out["trigger"]
            metadata["held_out"] = {"correlation": held_out["correlation"], "trigger": score}
            print(f"held out ({held_out['minutes']:.1f} min): correlation per axis "
                  f"{_fmt(held_out['correlation'])}; trigger sensitivity "
                  f"{score['detected']}/{score['events']}, "
                  f"{score['false_per_min']:.2f} false/min")
        path = save_decoder(out, result.decoder, result.trigger, metadata)
    except ValueError as e:
        print(f"error: {str(e).splitlines()[0]}", file=sys.stderr)
        return 2
    print(f"calibrated in {result.wall_time_s:.1f} s; wrote {path} "
          f"(dims {result.decoder.dims}, {result.decoder.n_units} units, "
          f"bin {1e3 * result.decoder.bin_s:.0f} ms, A diag "
          f"{_fmt(np.diag(result.decoder.A), 4)})")
    return 0


def _fmt(values, digits: int = 3) -> str:
    return "[" + ", ".join(f"{v:.{digits}f}" for v in values) + "]"
