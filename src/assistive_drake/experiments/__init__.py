"""Code that builds and runs diagrams to measure something (DESIGN §2): the fault matrix, the
face-contact trials (ISO/TS 15066) and grasp-placement runs."""

from .face_contact import CASES, ContactTrial, face_contact_trial
from .fault_matrix import FaultCase, default_cases, run_case, run_matrix
from .placement import PlacementRun, run_placement, set_placement

__all__ = ["CASES", "ContactTrial", "FaultCase", "PlacementRun", "default_cases",
           "face_contact_trial", "run_case", "run_matrix", "run_placement", "set_placement"]
