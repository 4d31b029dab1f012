import math

import pytest

from shared.config import Config, ConfigError, apply_overrides, describe, load_config


def test_defaults_are_the_papers():
    c = Config()
    assert c.robot.body_width_m == 0.8
    assert c.laser.beams == 660
    assert math.degrees(c.laser.angle_increment_rad * (c.laser.beams - 1)) == pytest.approx(219.67, abs=0.01)
    assert c.laser.range_max_m == 25.0 and c.laser.views_per_s == 15.0
    assert c.explorer.move_m == 0.8 and c.explorer.obstruction_margin_m == 0.15
    assert c.explorer.stretch_min_m == 7.0 and c.explorer.orientation_window == 40
    assert c.explorer.decisions_per_candidate == 750 and c.explorer.minutes == 20.0
    assert c.navigation.actions_per_target == 750
    assert c.actions.forward_m == [0.1, 0.2, 0.4, 0.8, 1.6, 3.2] and len(c.actions.rotate_rad) == 4


def test_every_field_is_documented():
    for key, _, text in describe():
        assert text, f"{key} has no doc"


def test_yaml_file_and_command_line_overrides_combine(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("laser:\n  beams: 360\nsim:\n  linear_speed_m_s: 0.5\n")
    c = load_config(p, ["laser.range_max_m=10", "actions.forward_m=[0.5, 1.0]"])
    assert c.laser.beams == 360 and c.sim.linear_speed_m_s == 0.5
    assert c.laser.range_max_m == 10.0 and c.actions.forward_m == [0.5, 1.0]


def test_an_unknown_key_in_a_file_names_the_file_and_key(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("laser:\n  beam: 360\n")
    with pytest.raises(ConfigError, match=r"c\.yaml: laser\.beam: unknown setting"):
        load_config(p)


def test_a_wrong_type_override_is_refused():
    with pytest.raises(ConfigError, match=r"laser\.beams: expected an integer"):
        apply_overrides(Config(), ["laser.beams=many"])


def test_an_impossible_value_is_refused():
    with pytest.raises(ConfigError, match=r"laser\.range_min_m: must be < laser\.range_max_m \(10\), got 12"):
        apply_overrides(Config(), ["laser.range_max_m=10", "laser.range_min_m=12"])


def test_the_realistic_noise_preset_comes_before_any_set_and_an_unknown_one_is_refused():
    from shared.config import NOISE_PRESETS, noise_overrides

    cfg = load_config(None, noise_overrides("realistic") + ["laser.range_noise_m=0.05"])
    assert cfg.laser.range_noise_m == 0.05 and cfg.laser.dropout_prob == NOISE_PRESETS["realistic"]["laser.dropout_prob"]
    assert cfg.sim.motion_noise >= 0.05 and cfg.sim.turn_noise_rad >= 0.03 and cfg.laser.dropout_prob >= 0.01
    assert noise_overrides(None) == [] and noise_overrides("none") == []
    with pytest.raises(ConfigError, match="--noise 'loud': not a noise preset"):
        noise_overrides("loud")


def test_semaforr_config_prints_the_noise_preset_with_its_datasheet_figures(capsys):
    from services.cli import main

    assert main(["config", "--noise", "realistic"]) == 0
    out = capsys.readouterr().out
    assert "laser.dropout_prob = 0.01" in out and "UTM-30LX" in out
