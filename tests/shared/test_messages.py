import math

import msgpack
import numpy as np
import pytest

from shared.messages import (ActRequest, Action, MessageError, Pose, ResetRequest, SimReply, View, decode,
                             encode)


def a_view(**kw) -> View:
    n = 660
    inc = math.radians(1 / 3)
    base = dict(run_id="r", step=3, sim_time_s=1.5, pose=Pose(1.0, 2.0, 0.5), angle_min=-(n - 1) / 2 * inc,
                angle_max=(n - 1) / 2 * inc, angle_increment=inc, range_min=0.0, range_max=25.0,
                ranges=np.linspace(0.5, 25, n).astype("<f4").tobytes(), collided=False, action=Action("forward", 2))
    base.update(kw)
    return View(**base)


def tampered(msg, **changes) -> bytes:
    body = msgpack.unpackb(encode(msg), raw=False)
    for key, value in changes.items():
        if value is KeyError:
            del body[key]
        else:
            body[key] = value
    return msgpack.packb(body, use_bin_type=True)


def test_a_view_survives_the_round_trip_bit_for_bit():
    v = a_view()
    back = decode(encode(v), View)
    assert back == v
    assert np.array_equal(back.ranges_array(), v.ranges_array())


def test_every_request_kind_round_trips():
    for msg in (ResetRequest("r", "corridor", Pose(1, 2, 3), 7), ResetRequest("r"),
                ActRequest("r", 4, Action("left", 1)), SimReply(ok=True, view=a_view()),
                SimReply(ok=False, error="no")):
        assert decode(encode(msg), type(msg)) == msg


def test_truncated_msgpack_is_a_message_error_not_a_crash():
    payload = encode(a_view())
    with pytest.raises(MessageError, match="not msgpack"):
        decode(payload[: len(payload) // 2], View)


def test_a_wrong_type_names_the_field():
    with pytest.raises(MessageError) as err:
        decode(tampered(a_view(), step="three"), View)
    assert err.value.field == "step" and "integer" in err.value.problem


def test_a_nested_wrong_type_names_the_nested_field():
    bad = tampered(a_view(), pose={"x": 1.0, "y": "north", "theta": 0.0})
    with pytest.raises(MessageError, match=r"view\.pose\.y: expected a number"):
        decode(bad, View)


def test_nan_and_infinite_ranges_are_refused():
    n = 660
    r = np.full(n, 3.0, dtype="<f4")
    r[10] = np.nan
    with pytest.raises(MessageError, match="ranges: contains NaN"):
        decode(tampered(a_view(), ranges=r.tobytes()), View)
    r[10] = np.inf
    with pytest.raises(MessageError, match="ranges: contains NaN or infinite"):
        decode(tampered(a_view(), ranges=r.tobytes()), View)


def test_a_nan_pose_is_refused():
    with pytest.raises(MessageError, match="pose.x: expected a finite number"):
        decode(tampered(a_view(), pose={"x": float("nan"), "y": 0.0, "theta": 0.0}), View)


def test_ranges_that_disagree_with_the_scan_metadata_are_refused():
    with pytest.raises(MessageError, match="ranges: 10 beams, but .* describe 660"):
        decode(tampered(a_view(), ranges=np.ones(10, "<f4").tobytes()), View)


def test_a_huge_array_is_refused():
    with pytest.raises(MessageError, match="beams"):
        decode(tampered(a_view(), ranges=b"\0" * (4 * 200_001)), View)


def test_an_unknown_schema_version_is_refused():
    with pytest.raises(MessageError, match="unsupported schema version 99"):
        decode(tampered(a_view(), v=99), View)


def test_a_negative_step_is_refused():
    with pytest.raises(MessageError, match=r"act\.step: must be >= 0"):
        decode(tampered(ActRequest("r", 1, Action("pause", 0)), step=-4), ActRequest)


def test_an_unknown_action_kind_names_the_action_field():
    with pytest.raises(MessageError, match=r"act\.action\.kind: expected one of forward, left, right, pause"):
        decode(tampered(ActRequest("r", 1, Action("pause", 0)), action={"kind": "jump", "size": 0}), ActRequest)


def test_a_missing_field_and_an_unknown_field_are_named():
    with pytest.raises(MessageError, match=r"act\.step: missing"):
        decode(tampered(ActRequest("r", 1, Action("pause", 0)), step=KeyError), ActRequest)
    with pytest.raises(MessageError, match=r"act\.speed: unknown field"):
        decode(tampered(ActRequest("r", 1, Action("pause", 0)), speed=3), ActRequest)


def test_a_message_of_another_kind_is_refused():
    with pytest.raises(MessageError, match="expected 'act', got 'reset'"):
        decode(encode(ResetRequest("r")), ActRequest)


def test_an_advise_request_from_before_the_enclosure_question_still_decodes_and_a_negative_one_is_refused():
    from shared.messages import AdviseRequest, Point

    req = AdviseRequest("r", 4, Point(1.0, 2.0))
    assert decode(tampered(req, enclosure_m=KeyError), AdviseRequest).enclosure_m == 0.0  # asks nothing
    with pytest.raises(MessageError, match="enclosure_m: must be finite and >= 0"):
        decode(tampered(req, enclosure_m=-0.8), AdviseRequest)


def test_a_plan_request_carries_its_legs_and_one_without_them_still_decodes():
    from shared.messages import PlanRequest, Point, legs_bytes

    req = PlanRequest("r", Point(1.0, 2.0), Point(9.0, 2.0), legs_bytes({3: 1.25, 0: 4.0}), legs_bytes({7: 0.5}))
    back = decode(encode(req), PlanRequest)
    assert back.legs() == ({0: 4.0, 3: 1.25}, {7: 0.5})
    plain = decode(tampered(req, start_legs=KeyError, end_legs=KeyError), PlanRequest)
    assert plain.legs() == ({}, {})  # a request from before the legs: the paper's endpoint rules
    for bad, why in ((legs_bytes({2: 1.0})[:-3], "is not \\(region, cost\\) float64 pairs"),
                     (np.array([[1.5, 2.0]], "<f8").tobytes(), "whole numbers"),
                     (np.array([[1.0, -2.0]], "<f8").tobytes(), "costs >= 0"),
                     (np.array([[1.0, np.inf]], "<f8").tobytes(), "NaN or infinite")):
        with pytest.raises(MessageError, match=f"end_legs: .*{why}"):
            decode(tampered(req, end_legs=bad), PlanRequest)


def test_a_legs_question_names_the_centres_the_advisors_cost_and_a_bad_one_names_its_field():
    from shared.messages import LegsReply, LegsRequest, Point, legs_bytes, xy_bytes

    req = LegsRequest("r", 12, Point(1.0, 2.0), Point(9.0, 2.0), xy_bytes([(3.0, 2.0), (7.0, 2.5)]), 0.3, 0.8, 15.0)
    back = decode(encode(req), LegsRequest)
    assert back.step == 12 and back.centre_array().tolist() == [[3.0, 2.0], [7.0, 2.5]]
    reply = decode(encode(LegsReply(True, 12, legs_bytes({1: 2.5}), legs_bytes({0: 6.0, 1: 2.0}))), LegsReply)
    assert reply.legs() == ({1: 2.5}, {0: 6.0, 1: 2.0})
    for field, bad, why in (("centres", xy_bytes([(1.0, np.nan)]), "NaN or infinite"),
                            ("centres", b"\0" * 12, "is not \\(x, y\\) float64 pairs"),
                            ("margin_m", -1.0, "finite and > 0"), ("target_within_m", np.inf, "finite number"),
                            ("step", -1, ">= 0")):
        with pytest.raises(MessageError, match=f"{field}: .*{why}"):
            decode(tampered(req, **{field: bad}), LegsRequest)
    with pytest.raises(MessageError, match="start_legs: .*costs >= 0"):
        decode(tampered(LegsReply(True, 1), start_legs=np.array([[1.0, -2.0]], "<f8").tobytes()), LegsReply)
