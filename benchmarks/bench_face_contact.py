"""Benchmark: ISO/TS 15066 contact forces on the user's face, reflexes on and off.

    python benchmarks/bench_face_contact.py [--cases hand_into_face head_into_bottle]

(a) ``hand_into_face``: the open hand driven into the face with the head's keep-out wall
off, with the slow zone around the head (0.08 m/s) and without it (the HMI's 0.25 m/s); (b) ``head_into_bottle``: the head moved 10 cm into the held bottle
at 0.5 m/s during the drink. One JSON line per run: the transient peak (1 ms samples), the
quasi-static force (from 50 ms after the first touch), the pressure proxy, the detection
time, and the margin to the face's 65 N (negative: over it).
"""

import argparse

from common import emit

from assistive_drake.experiments.face_contact import CASES, face_contact_trial


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="+", choices=CASES, default=list(CASES))
    args = parser.parse_args()
    for case in args.cases:
        for slow_zone in ((True, False) if case == "hand_into_face" else (True,)):
            for reflexes in (True, False):
                trial = face_contact_trial(case, reflexes, slow_zone)
                zone = "" if case != "hand_into_face" else \
                    f"_slow_zone_{'on' if slow_zone else 'off'}"
                emit(figure=f"{case}{zone}_reflexes_{'on' if reflexes else 'off'}",
                     value=trial.peak_force_N, unit="N", **trial.row())


if __name__ == "__main__":
    main()
