"""ContactForceMeter: a resting bottle presses on the table with its weight."""

import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from assistive_drake.analysis.contact_force_meter import ContactForceMeter
import copy
import dataclasses

from assistive_drake.scenario import BOTTLE_FILL_MASS_KG
from assistive_drake.station import add_station


@pytest.mark.parametrize("fill", ["half", "full"])
def test_resting_bottle_weighs_on_the_table(scene, fill):
    builder = DiagramBuilder()
    # Hydroelastic, as the meter was validated: with point contact (the scene file's
    # default) the resting bottle's few contact points still ring at 0.5 s (5.58 N for 5.40).
    plant_config = copy.copy(scene.plant_config)
    plant_config.contact_model = "hydroelastic_with_fallback"
    scenario = dataclasses.replace(scene, plant_config=plant_config,
                                   bottle=dataclasses.replace(scene.bottle, fill=fill))
    station = add_station(builder, scenario)  # the scene file's drivers: arm and hand hold
    plant = station.plant
    table, bottle = (plant.GetModelInstanceByName(n) for n in ("table", "bottle"))
    meters = [builder.AddNamedSystem(name, ContactForceMeter(plant, station.scene_graph, a, b))
              for name, a, b in (("bottle_on_table", [bottle], [table]),
                                 ("table_under_bottle", [table], [bottle]),
                                 ("arm_on_table", [station.arm], [table]))]
    for meter in meters:
        assert meter.get_input_port_contact_results().get_name() == "contact_results"
        assert meter.get_output_port_force().get_name() == "force"
        builder.Connect(station.output("contact_results"),
                        meter.get_input_port_contact_results())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    station.set_default_parameters(plant.GetMyMutableContextFromRoot(context))
    Simulator(diagram, context).AdvanceTo(0.5)
    force = [m.get_output_port_force().Eval(m.GetMyContextFromRoot(context))[0] for m in meters]
    weight = BOTTLE_FILL_MASS_KG[fill] * 9.81
    assert force[0] == pytest.approx(weight, rel=0.02)
    assert force[1] == pytest.approx(force[0], rel=1e-12)  # action = reaction
    assert force[2] == 0.0
    peak = meters[0].get_output_port_peak_force().Eval(meters[0].GetMyContextFromRoot(context))
    assert peak[0] >= force[0]
