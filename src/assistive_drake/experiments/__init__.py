"""Code that builds and runs diagrams to measure something (DESIGN §2): the fault matrix, the
face-contact trials (ISO/TS 15066), grasp-placement runs, the decoder's calibration sessions,
a scenario's poles, Monte Carlo studies on Dask, and the benchmarks run together."""

from .bench import run_bench, write_bench
from .calibration import calibrate, calibrate_and_save, decoding_vs_units, evaluate, run_session
from .face_contact import CASES, ContactTrial, face_contact_trial
from .fault_matrix import FaultCase, default_cases, run_case, run_matrix
from .linearization import linearize_scenario
from .placement import PlacementRun, run_placement, set_placement
from .study import Study, StudyGrid, TrialSpec, load_study, run_study, run_trial

__all__ = ["CASES", "ContactTrial", "FaultCase", "PlacementRun", "Study", "StudyGrid",
           "TrialSpec", "calibrate", "calibrate_and_save", "decoding_vs_units",
           "default_cases", "evaluate", "face_contact_trial", "linearize_scenario",
           "load_study", "run_bench", "run_case", "run_matrix", "run_placement",
           "run_session", "run_study", "run_trial", "set_placement", "write_bench"]
