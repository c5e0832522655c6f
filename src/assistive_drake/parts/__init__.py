"""Parts that sit outside the station, and :func:`finish`, which makes a :class:`BuiltDiagram`.

A top-level diagram is the station plus parts, composed (DESIGN §2)::

    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    source = builder.AddNamedSystem("velocity_profile", ...)
    builder.Connect(source.get_output_port(), station.input("arm.V_WT_commanded"))
    logs = add_logs(builder, {"X_WT": station.output("arm.X_WT")}, period=0.005)
    built = finish(builder, station, logs=logs)

Each ``add_*`` returns a dataclass of its systems and ports.
"""

from .built_diagram import BuiltDiagram, add_meshcat, finish
from .face_tracker import FaceTrackerPart, add_face_tracker
from .hmi import HmiPart, add_hmi, add_hmi_link_faults
from .logs import LogTrace, Logs, add_logs

__all__ = ["BuiltDiagram", "FaceTrackerPart", "HmiPart", "LogTrace", "Logs", "add_face_tracker",
           "add_hmi", "add_hmi_link_faults", "add_logs", "add_meshcat", "finish"]
