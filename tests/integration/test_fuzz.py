"""Garbage at every service's keys over Zenoh: nothing crashes, everything is counted, and a
valid run through the same processes still completes."""

import pytest

from services.fuzz_bus import TAKERS, fuzz_system

pytestmark = pytest.mark.integration

INPUTS = 60


def test_garbage_at_every_key_is_counted_and_a_valid_run_afterwards_completes():
    out = fuzz_system(inputs=INPUTS, seed=3, progress=lambda *_: None)
    assert set(out["per_key"]) == set(TAKERS)
    assert all(n == INPUTS for n in out["per_key"].values()), out["per_key"]
    for name, row in out["services"].items():
        assert row["alive"], name
        assert row["inputs"] >= INPUTS, name
        assert row["counted_as_dropped"] == row["inputs"], (name, row)  # counted, each one
    assert out["valid_run"]["arbiter_exit"] == 0
    assert out["valid_run"]["targets_reached"] >= 1
    assert {"truncate", "nan_ranges", "huge_array", "unknown_version", "negative_step", "wrong_type"} <= \
        set(out["mutations"])
