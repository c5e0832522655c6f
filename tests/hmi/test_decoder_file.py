"""save_decoder / load_decoder: round trip, and one-line errors for bad files."""

import json

import numpy as np
import pytest

from assistive_drake.hmi import (KalmanDecoderParams, SimulatedParticipantParams, TriggerModel,
                                 TriggerParams, load_decoder, save_decoder)


def decoder(d=3, n=6):
    rng = np.random.default_rng(0)
    return KalmanDecoderParams(A=0.98 * np.eye(d), H=rng.normal(size=(n, d)),
                               W=1e-4 * np.eye(d), Q=np.diag(rng.uniform(1, 2, n)),
                               c=rng.uniform(1, 30, n), bin_s=0.02)


def test_round_trip(tmp_path):
    dec = decoder()
    trig = TriggerModel(coef=np.arange(6.0), intercept=-3.0,
                        params=TriggerParams(threshold=0.8))
    meta = {"participant": SimulatedParticipantParams(), "seed": 4, "corr": np.array([0.9])}
    path = save_decoder(tmp_path / "dec", dec, trig, meta)
    assert path.name == "dec.npz" and path.stat().st_size < 200_000
    loaded = load_decoder(path)
    for name in ("A", "H", "W", "Q", "c"):
        np.testing.assert_array_equal(getattr(loaded.decoder, name), getattr(dec, name))
    assert loaded.decoder.bin_s == 0.02 and loaded.decoder.dims == 3
    np.testing.assert_array_equal(loaded.trigger.coef, trig.coef)
    assert loaded.trigger.intercept == -3.0 and loaded.trigger.params.threshold == 0.8
    assert loaded.metadata["seed"] == 4
    assert loaded.participant() == SimulatedParticipantParams()
    no_trigger = load_decoder(save_decoder(tmp_path / "b.npz", decoder(2)))
    assert no_trigger.trigger is None and no_trigger.participant() is None


def rewrite(path, **changes):
    with np.load(path) as f:
        items = {k: f[k] for k in f.files}
    for k, v in changes.items():
        if v is None:
            items.pop(k)
        else:
            items[k] = v
    np.savez(path, **items)


@pytest.mark.parametrize("make,fragment", [
    (lambda p: None, "no such file"),
    (lambda p: p.write_bytes(b"not a zip file at all"), "cannot read it as .npz"),
    (lambda p: np.save(open(p, "wb"), np.zeros(3)), "single array"),
    (lambda p: rewrite(save_decoder(p, decoder()), H=None), "missing 'H'"),
    (lambda p: rewrite(save_decoder(p, decoder()), format=np.array("other")), "format is"),
    (lambda p: rewrite(save_decoder(p, decoder()), format_version=np.array(9)),
     "format_version 9"),
    (lambda p: rewrite(save_decoder(p, decoder()), Q=np.eye(3)), "Q must have shape"),
    (lambda p: rewrite(save_decoder(p, decoder()), n_units=np.array(5)), "dims/n_units"),
    (lambda p: rewrite(save_decoder(p, decoder()), W=-np.eye(3)), "positive definite"),
    (lambda p: rewrite(save_decoder(p, decoder()), metadata=np.array("{bad")), "not JSON"),
])
def test_bad_files_are_one_line_errors(tmp_path, make, fragment):
    path = tmp_path / "x.npz"
    make(path)
    with pytest.raises(ValueError) as info:
        load_decoder(path)
    message = str(info.value)
    assert fragment in message and str(path) in message and "\n" not in message


def test_truncated_file(tmp_path):
    path = save_decoder(tmp_path / "t.npz", decoder())
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(ValueError, match="not a usable decoder file"):
        load_decoder(path)


def test_trigger_unit_mismatch_on_save(tmp_path):
    trig = TriggerModel(coef=np.ones(4), intercept=0.0, params=TriggerParams())
    with pytest.raises(ValueError, match="4 units"):
        save_decoder(tmp_path / "m.npz", decoder(), trig)
