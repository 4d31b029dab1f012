"""Every setting, set to a value it does not allow through the real command line, is refused
with one line naming it (exit 2, no traceback), whether `--set` comes before or after the
subcommand. The settings are enumerated from the config itself, so a new field is covered the
day it is added, and a number without a declared range fails here."""

import dataclasses
import typing

import pytest

from services.cli import main
from shared.config import Config, ConfigError, override, settings
from shared.params import Allowed


def _bad_number(allowed: Allowed, tp) -> str:
    if allowed.lo is not None:
        bad = allowed.lo if allowed.lo_open else allowed.lo - 1
    else:
        bad = allowed.hi if allowed.hi_open else allowed.hi + 1
    return str(int(bad)) if tp is int else repr(float(bad))


def bad_values(key: str, allowed: Allowed, tp) -> list[str]:
    """Values (as typed after `=`) that `key` must refuse, from what it declares it allows."""
    if typing.get_origin(tp) is list:
        (item,) = typing.get_args(tp)
        if dataclasses.is_dataclass(item):  # the advisors' entries
            return ["[Wanderlust]", "5"]
        out = ["5"]
        if allowed.min_items:
            out.append("[]")
        if item in (int, float):
            assert allowed.lo is not None or allowed.hi is not None, f"{key}: items have no declared range"
            out.append(f"[{_bad_number(allowed, item)}]")
        return out
    if tp is bool:
        return ["maybe"]
    if tp is str:
        return ["nonesuch", "[1]"] if allowed.choices else ["[1]"]
    assert tp in (int, float), f"{key}: unexpected type {tp!r}"
    assert allowed.lo is not None or allowed.hi is not None, f"{key}: a number without a declared range"
    return [_bad_number(allowed, tp), "[1]"]


CASES = [(key, bad) for key, _, _, allowed, tp in settings(Config()) for bad in bad_values(key, allowed, tp)]


def one_error_line(capsys, argv) -> str:
    code = main(argv)
    out = capsys.readouterr()
    assert code == 2, (argv, out)
    lines = out.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("semaforr: error: "), (argv, out.err)
    assert "Traceback" not in out.err
    return lines[0]


def test_every_setting_is_enumerated_advisor_parameters_included():
    keys = {key for key, *_ in settings(Config())}
    assert {"explorer.cell_m", "advisors.tier3.Greedy.weight", "advisors.tier1.FindAWay.params.replan_decisions",
            "advisors.tier1.Victory.params.within_m", "robot.move_margin_m"} <= keys
    assert {key for key, _ in CASES} == keys


@pytest.mark.parametrize("key,bad", CASES, ids=[f"{k}={b}" for k, b in CASES])
def test_a_value_a_setting_does_not_allow_is_one_line_naming_it(capsys, key, bad):
    after = one_error_line(capsys, ["config", "--set", f"{key}={bad}"])
    assert key in after
    before = one_error_line(capsys, ["--set", f"{key}={bad}", "config"])
    assert before == after


@pytest.mark.parametrize("value,says", [
    ("[Greedy, Wanderlust]", "advisors.tier3.Wanderlust: unknown advisor 'Wanderlust'"),
    ("[{weight: 1}]", "advisors.tier3[0]: expected an advisor's name or a mapping with a name"),
    ("[{name: Greedy, colour: red}]", "advisors.tier3.Greedy.colour: unknown key of an advisor entry"),
    ("[{name: Greedy, weight: heavy}]", "advisors.tier3.Greedy.weight: expected a finite number"),
    ("[{name: Greedy, params: {facing: 1}}]", "advisors.tier3.Greedy.params.facing: unknown setting"),
    ("[Greedy, Greedy]", "advisors.tier3.Greedy: the name is listed twice"),
    ("[{name: G, class: 'no.such.module:G'}]", "advisors.tier3.G: cannot import 'no.such.module'"),
    ("[{name: W, class: 'tests.fixtures.my_advisors:Misspelt'}]",
     "advisors.tier3.W: tests.fixtures.my_advisors:Misspelt does not implement comment(situation, actions)"),
    ("[{name: W, class: 'tests.fixtures.my_advisors:NoTier'}]", "is not an advisor"),
    ("[Victory]", "advisors.tier3.Victory: Victory is a tier-1 advisor, not tier 3"),
])
def test_a_malformed_advisor_entry_is_one_line_naming_it(capsys, value, says):
    assert says in one_error_line(capsys, ["config", "--set", f"advisors.tier3={value}"])


def test_the_old_parallel_weights_say_where_the_weights_went(capsys):
    line = one_error_line(capsys, ["--set", "advisors.weights=[1, 1]", "config"])
    assert "advisors.weights: no longer a setting" in line and "advisors.tier3.<name>.weight" in line
    assert "advisors.tier1.Victory.weight: a tier-1 advisor has no weight" in \
        one_error_line(capsys, ["config", "--set", "advisors.tier1.Victory.weight=2"])


def test_a_missing_or_unreadable_config_file_is_one_line(capsys, tmp_path):
    assert "no such config file" in one_error_line(capsys, ["--config", str(tmp_path / "none.yaml"), "config"])
    bad = tmp_path / "bad.yaml"
    bad.write_text("laser: [1\n  beams: 3\n")
    assert f"{bad}: not valid YAML" in one_error_line(capsys, ["config", "--config", str(bad)])
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text("advisors:\n  tier3:\n    - name: Greedy\n      weight: -1\n")
    assert f"{wrong}: advisors.tier3.Greedy.weight: must be >= 0, got -1" in \
        one_error_line(capsys, ["config", "--config", str(wrong)])
    listed = tmp_path / "list.yaml"
    listed.write_text("- 1\n")
    assert f"{listed}: the config: expected a mapping" in one_error_line(capsys, ["config", "--config", str(listed)])


def test_a_change_from_code_goes_through_the_same_checks():
    cfg = override(Config(), "explorer.minutes", 3)
    assert cfg.explorer.minutes == 3.0
    with pytest.raises(ConfigError, match=r"^--minutes -1: explorer\.minutes: must be > 0, got -1$"):
        override(cfg, "explorer.minutes", -1, flag="--minutes")
    assert override(cfg, "advisors.tier3.Greedy.weight", 2).advisors.tier3[0].weight == 2.0


def test_semaforr_config_prints_every_advisor_parameter_with_its_doc(capsys):
    assert main(["config", "--set", "advisors.tier1.FindAWay.params.replan_decisions=20"]) == 0
    out = capsys.readouterr().out
    assert "advisors.tier1.FindAWay.params.replan_decisions = 20\n    recompute the way" in out
    assert "advisors.tier3.Greedy.weight = 1.0\n" in out
