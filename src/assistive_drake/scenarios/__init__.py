"""One module per top-level diagram other than the assisted task (:mod:`assistive_drake.tasks`):
reach, grasp, slip, fetch, face tracking, the scene alone.

Each module defines its scenario schema (``SCHEMA``) and ``build(scenario, meshcat)``, and may
define ``check`` and ``add_arguments`` / ``apply_arguments``; the scenario files name them in
``diagram:`` (:data:`assistive_drake.scenario_files.DIAGRAMS`).
"""
