"""ContactForceMeter: a resting bottle presses on the table with its weight."""

import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from assistive_drake.analysis.contact_force_meter import ContactForceMeter
import copy
import dataclasses

from assistive_drake.bottle import BOTTLE_FILL_MASS_KG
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


@pytest.mark.parametrize("contact_model", ["point", "hydroelastic_with_fallback"])
def test_the_pressure_proxy_of_a_resting_sphere(contact_model):
    """A 1 kg sphere (r = 2 cm) on the ground: point contact, m g / (π r²); hydroelastic
    (a compliant sphere), m g over the contact surface's area."""
    import numpy as np
    from pydrake.geometry import Box, ProximityProperties, Sphere
    from pydrake.geometry import AddCompliantHydroelasticProperties, AddContactMaterial
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.multibody.tree import SpatialInertia, UnitInertia
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(
        time_step=0.001, discrete_contact_approximation="sap",
        contact_model=contact_model), builder)
    ball = plant.AddModelInstance("ball")
    r, m = 0.02, 1.0
    body = plant.AddRigidBody("ball", ball, SpatialInertia(m, np.zeros(3),
                                                          UnitInertia.SolidSphere(r)))
    props = ProximityProperties()
    AddContactMaterial(dissipation=50.0, point_stiffness=1e5, properties=props)
    AddCompliantHydroelasticProperties(resolution_hint=0.005, hydroelastic_modulus=1e6,
                                       properties=props)
    plant.RegisterCollisionGeometry(body, RigidTransform(), Sphere(r), "ball", props)
    ground_props = ProximityProperties()
    AddContactMaterial(dissipation=50.0, point_stiffness=1e5, properties=ground_props)
    from pydrake.geometry import AddRigidHydroelasticProperties
    AddRigidHydroelasticProperties(resolution_hint=0.01, properties=ground_props)
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform([0, 0, -0.05]),
                                    Box(1, 1, 0.1), "ground", ground_props)
    plant.Finalize()
    meter = builder.AddSystem(ContactForceMeter(plant, scene_graph, [ball],
                                                [plant.world_body().model_instance()]))
    builder.Connect(plant.get_contact_results_output_port(),
                    meter.get_input_port_contact_results())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant.SetFreeBodyPose(plant.GetMyMutableContextFromRoot(context), body,
                          RigidTransform([0, 0, r - 1e-4]))
    Simulator(diagram, context).AdvanceTo(1.0)
    mc = meter.GetMyContextFromRoot(context)
    force = meter.get_output_port_force().Eval(mc)[0]
    pressure = meter.get_output_port_pressure().Eval(mc)[0]
    assert force == pytest.approx(m * 9.81, rel=1e-3)
    if contact_model == "point":
        assert pressure == pytest.approx(force / (np.pi * r * r) * 1e-4, rel=1e-9)
    else:
        results = plant.get_contact_results_output_port().Eval(
            plant.GetMyContextFromRoot(context))
        area = results.hydroelastic_contact_info(0).contact_surface().total_area()
        assert 0 < area < np.pi * r * r
        assert pressure == pytest.approx(force / area * 1e-4, rel=1e-3)
    assert meter.get_output_port_peak_pressure().Eval(mc)[0] >= pressure
