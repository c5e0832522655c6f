"""Shared helper of the model tests: load one model of models/ into a fresh plant."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Callable

from pydrake.geometry import SceneGraph
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import Context, Diagram, DiagramBuilder

MODELS_DIR = Path(__file__).resolve().parents[2] / "models"
PACKAGE_XML = MODELS_DIR / "package.xml"


@dataclasses.dataclass
class Loaded:
    plant: MultibodyPlant
    scene_graph: SceneGraph
    model: ModelInstanceIndex
    diagram: Diagram
    context: Context  # the diagram's context
    plant_context: Context


def load(file_name: str,
         before_finalize: Callable[[MultibodyPlant, ModelInstanceIndex], None] | None = None
         ) -> Loaded:
    """Parses ``package://assistive_drake/<file_name>`` into a MultibodyPlant(time_step=0.001).

    Parsing is strict: a warning of Drake's parser (an unsupported element, say) fails.
    ``before_finalize(plant, model)`` may weld frames before the plant is finalized.
    """
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.001)
    parser = Parser(plant)
    parser.SetStrictParsing()
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    (model,) = parser.AddModels(url=f"package://assistive_drake/{file_name}")
    if before_finalize is not None:
        before_finalize(plant, model)
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    return Loaded(plant, scene_graph, model, diagram, context,
                  plant.GetMyMutableContextFromRoot(context))


def weld_to_world(frame_name: str):
    """A ``before_finalize`` that welds the model's frame ``frame_name`` to the world."""
    def weld(plant: MultibodyPlant, model: ModelInstanceIndex) -> None:
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(frame_name, model))
    return weld
