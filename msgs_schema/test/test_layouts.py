"""Labelled Float64MultiArray layouts: round trip, and clear errors on malformed messages."""
import numpy as np
import pytest
from std_msgs.msg import Float64MultiArray

from msgs_schema.layouts import (
    MAX_ABS_VALUE, Encoder, Layout, SchemaError, controller_state_layout, decode_effort_command, reference_layout,
)


def test_reference_round_trip_and_self_description():
    layout = reference_layout(2)
    msg = layout.encode({"stamp": 0.25, "position": [1, 2], "velocity": [3, 4],
                         "acceleration": [5, 6]})
    assert [d.label for d in msg.layout.dim] == ["stamp", "position", "velocity", "acceleration"]
    assert [d.size for d in msg.layout.dim] == [1, 2, 2, 2]
    assert Layout.of(msg) == layout
    out = layout.decode(msg)
    np.testing.assert_array_equal(out["velocity"], [3, 4])
    assert out["stamp"][0] == 0.25


def test_controller_state_sizes_follow_the_law():
    layout = controller_state_layout(3, n_parameters=4, n_gains=3, with_estimator=True)
    sizes = dict(layout.fields)
    assert sizes["parameter_estimate"] == 4 and sizes["gain"] == 3
    assert sizes["gain_matrix_norm"] == 1 and sizes["prediction_error"] == 3
    plain = dict(controller_state_layout(3).fields)
    assert plain["parameter_estimate"] == 0 and plain["gain_matrix_norm"] == 0


@pytest.mark.parametrize("mutate, reason", [
    (lambda m: setattr(m, "data", [0.0] * 6), "6 values where the layout has 7"),
    (lambda m: setattr(m.layout.dim[1], "label", "pos"), "differs from the expected"),
    (lambda m: setattr(m.layout.dim[1], "size", 3), "differs from the expected"),
    (lambda m: m.data.__setitem__(2, float("nan")), "non-finite"),
    (lambda m: setattr(m.layout, "data_offset", 1), "data_offset"),
])
def test_malformed_messages_raise_with_reason(mutate, reason):
    layout = reference_layout(2)
    msg = layout.encode({"stamp": 0, "position": [0, 0], "velocity": [0, 0],
                         "acceleration": [0, 0]})
    mutate(msg)
    with pytest.raises(SchemaError, match=reason):
        layout.decode(msg)


def test_encoder_checks_sizes_and_reuses_its_message():
    enc = Encoder(reference_layout(1))
    a = enc.encode({"stamp": 0, "position": [1], "velocity": [2], "acceleration": [3]})
    b = enc.encode({"stamp": 1, "position": [1], "velocity": [2], "acceleration": [3]})
    assert a is b
    with pytest.raises(SchemaError, match="has 2 values, layout says 1"):
        enc.encode({"stamp": 0, "position": [1, 2], "velocity": [2], "acceleration": [3]})
    with pytest.raises(SchemaError, match="missing field 'acceleration'"):
        enc.encode({"stamp": 0, "position": [1], "velocity": [2]})
    with pytest.raises(SchemaError, match="duplicate"):
        Layout((("a", 1), ("a", 2)))


def test_effort_command_validation():
    np.testing.assert_array_equal(decode_effort_command(Float64MultiArray(data=[1.0, 2.0]), 2),
                                  [1.0, 2.0])
    for data, reason in (([1.0], "1 values, expected 2"), ([], "0 values"),
                         ([np.inf, 0.0], r"non-finite value \(inf\)"),
                         ([0.0, np.nan], r"non-finite value \(nan\)"),
                         ([1e300, 0.0], r"1e\+300, beyond \+-1e\+06"),
                         ([0.0, -1.000001e6], "beyond")):
        with pytest.raises(SchemaError, match=reason):
            decode_effort_command(Float64MultiArray(data=data), 2)


def test_effort_at_the_bound_accepted():
    np.testing.assert_array_equal(
        decode_effort_command(Float64MultiArray(data=[MAX_ABS_VALUE, -MAX_ABS_VALUE]), 2),
        [MAX_ABS_VALUE, -MAX_ABS_VALUE])


def test_layout_bound_only_where_asked():
    """Status counters may grow past the loop bound; a loop input may not."""
    layout = reference_layout(1)
    msg = layout.encode({"stamp": 2e6, "position": [0], "velocity": [0], "acceleration": [0]})
    assert layout.decode(msg)["stamp"][0] == 2e6
    with pytest.raises(SchemaError, match="2e\\+06, beyond"):
        layout.decode(msg, MAX_ABS_VALUE)


def test_encoder_writes_every_kind_of_value_as_numpy_reads_it():
    """A number, a numpy scalar, an integer, a tuple, float32 and 2-D arrays and a bool: the
    message holds np.asarray(value, float) of each, flattened in C order, to the bit."""
    layout = Layout((("a", 1), ("b", 1), ("c", 1), ("d", 2), ("e", 3), ("f", 4), ("g", 1), ("h", 0)))
    values = {"a": 0.1, "b": np.float64(1 / 3), "c": 7, "d": (2, 0.2), "e": np.float32([0.1, 2, 3]),
              "f": np.arange(4.0).reshape(2, 2) / 7, "g": True, "h": np.zeros(0)}
    expected = np.concatenate([np.asarray(values[k], dtype=float).reshape(-1) for k, _ in layout.fields])
    data = np.asarray(Encoder(layout).encode(values).data)
    assert data.tobytes() == expected.tobytes()
    assert layout.decode(Encoder(layout).encode(values))["f"].tobytes() == expected[8:12].tobytes()
