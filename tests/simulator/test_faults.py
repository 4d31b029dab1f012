"""The simulator's laser faults: what each does to a scan, and that each is seeded."""

import numpy as np
import pytest

from services.simulator.core import Simulator, laser_faults
from shared.config import NOISE_PRESETS, Config, apply_overrides
from shared.messages import Pose
from tests.helpers.simulation import box_world

HALLWAY = box_world(60.0, 3.0)  # beams down the hallway have no return within 25 m


def scan(config, seed=1, pose=(2.0, 1.5, 0.0)):
    return Simulator(HALLWAY, config).reset("r", Pose(*pose), seed=seed).ranges_array().astype(np.float64)


def test_a_beam_with_no_return_reports_range_max_exactly_under_range_noise():
    cfg = apply_overrides(Config(), ["laser.range_noise_m=0.05", "laser.range_noise_per_m=0.01"])
    exact, noisy = scan(Config()), scan(cfg)
    none = exact == cfg.laser.range_max_m
    assert none.sum() > 10
    assert (noisy[none] == cfg.laser.range_max_m).all()  # no wall at range_max
    assert np.abs(noisy[~none] - exact[~none]).max() > 0.05


def test_range_noise_grows_with_distance():
    las = apply_overrides(Config(), ["laser.range_noise_m=0.01", "laser.range_noise_per_m=0.01"]).laser
    rng = np.random.default_rng(0)
    near = laser_faults(np.full(20000, 1.0), las, 0.0, 25.0, rng) - 1.0
    far = laser_faults(np.full(20000, 10.0), las, 0.0, 25.0, rng) - 10.0
    assert np.std(near) == pytest.approx(np.hypot(0.01, 0.01), rel=0.05)
    assert np.std(far) == pytest.approx(np.hypot(0.01, 0.1), rel=0.05)


def test_dropouts_report_no_return_and_spurious_readings_are_short():
    las = apply_overrides(Config(), ["laser.dropout_prob=0.1", "laser.spurious_prob=0.05"]).laser
    r = laser_faults(np.full(20000, 5.0), las, 0.0, 25.0, np.random.default_rng(1))
    assert np.mean(r == 25.0) == pytest.approx(0.1 * 0.95 + 0.05 * 0.1 * 0.0, abs=0.01)
    short = r < 5.0
    assert np.mean(short) == pytest.approx(0.05 * 0.9, abs=0.01)
    assert (r[short] >= 0.0).all()


def test_every_fault_is_off_by_default_and_a_faulty_scan_repeats_for_a_seed():
    assert Config().laser.dropout_prob == 0 and Config().laser.spurious_prob == 0
    assert Config().laser.angle_jitter_rad == 0 and Config().laser.range_noise_per_m == 0
    cfg = apply_overrides(Config(), [f"{k}={v}" for k, v in NOISE_PRESETS["realistic"].items()])
    a, b, c = scan(cfg, 3), scan(cfg, 3), scan(cfg, 4)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.array_equal(scan(Config(), 3), scan(Config(), 4))  # exact: the seed changes nothing here
