"""SimulatedParticipant: intention + population wired, seeded, reproducible."""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from assistive_drake.hmi import (NeuralPopulationParams, SimulatedParticipant,
                                 SimulatedParticipantParams)
from assistive_drake.typed_yaml import replace_nested


def test_ports_and_parts():
    person = SimulatedParticipant()
    for name, size in (("p_WT", 3), ("p_WG", 3), ("trigger_cue", 1)):
        port = getattr(person, f"get_input_port_{name}")()
        assert port.get_name() == name and port.size() == size
    for name, size in (("spike_counts", 96), ("velocity_intended", 3), ("trigger_intended", 1)):
        port = getattr(person, f"get_output_port_{name}")()
        assert port.get_name() == name and port.size() == size
    assert person.population.tuning.tuned.sum() == person.params.population.n_tuned


def run(params, duration=2.0):
    builder = DiagramBuilder()
    person = builder.AddSystem(SimulatedParticipant(params))
    for name, value in (("p_WT", [0.5, 0.0, 0.9]), ("p_WG", [0.6, 0.1, 0.9]),
                        ("trigger_cue", [0.0])):
        src = builder.AddSystem(ConstantVectorSource(value))
        builder.Connect(src.get_output_port(), getattr(person, f"get_input_port_{name}")())
    logs = [LogVectorOutput(getattr(person, f"get_output_port_{n}")(), builder, 0.02)
            for n in ("spike_counts", "velocity_intended")]
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(duration)
    return [log.FindLog(sim.get_context()).data().T for log in logs]


def test_reproducible_bit_for_bit_and_seeded():
    a, b = run(SimulatedParticipantParams()), run(SimulatedParticipantParams())
    np.testing.assert_array_equal(a[0], b[0])
    other = SimulatedParticipantParams(population=NeuralPopulationParams(seed=5))
    assert not np.array_equal(run(other)[0], a[0])


def test_counts_encode_the_intention_one_bin_later():
    params = SimulatedParticipantParams()
    counts, v = run(params)
    person = SimulatedParticipant(params)
    # Row j of the counts encodes the intention of row j − 1 (one update later).
    expected = person.population.encode(v[:-1], np.zeros(len(v) - 1))
    np.testing.assert_array_equal(counts[1:], expected)


def test_mismatched_bins_are_an_error():
    params = replace_nested(SimulatedParticipantParams(), {"population.bin_s": 0.05})
    try:
        SimulatedParticipant(params)
    except ValueError as e:
        assert "bin_s" in str(e)
    else:
        raise AssertionError("expected a ValueError")
