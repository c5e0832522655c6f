"""Code that builds and runs diagrams to measure something (DESIGN §2): the fault matrix."""

from .fault_matrix import FaultCase, default_cases, run_case, run_matrix

__all__ = ["FaultCase", "default_cases", "run_case", "run_matrix"]
