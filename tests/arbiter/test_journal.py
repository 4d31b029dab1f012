"""The arbiter's journal: what a restarted arbiter reads back, and what it must not."""

import msgpack
import pytest

from services.arbiter.journal import JournalError, read_journal
from shared.journal import Journal


def _journal(path, episode="e1", run_id="r", config="c1"):
    j = Journal(path)
    j.write("begin", run_id=run_id, episode=episode, config=config, seed=0, ablation=False,
            targets=[[1.0, 2.0], [3.0, 4.0]], explore=[120.0, 70.0])
    j.write("initial", coverage_initial=0.2, model_initial={"regions": []})
    j.write("target", index=0, step=10, plan=None)
    j.write("decision", step=10, index=0, tier=1, advisor="Victory", action="forward[1]", rng="s10")
    j.write("decision", step=11, index=0, tier=3, advisor="ElbowRoom", action="left[0]", rng="s11")
    return j


def test_a_journal_cut_mid_record_reads_up_to_the_cut(tmp_path):
    path = tmp_path / "a.journal"
    _journal(path).close()
    record = msgpack.packb({"t": "decision", "step": 12, "index": 0, "tier": 1, "advisor": "Victory",
                            "action": "forward[1]", "rng": "s12"})
    with open(path, "ab") as f:
        f.write(record[:-5])  # the first part of a record: the writer died writing it
    where = read_journal(path, "r", "e1")
    assert where.current == (0, 10) and where.last_step == 11 and where.tiers == {1: 1, 3: 1}


def test_another_run_or_another_episode_is_not_resumed(tmp_path):
    path = tmp_path / "a.journal"
    _journal(path).close()
    assert read_journal(path, "other-run", "e1") is None
    assert read_journal(path, "r", "e2") is None  # the simulator was reset since


def test_a_decision_never_acted_on_is_taken_back(tmp_path):
    path = tmp_path / "a.journal"
    _journal(path).close()
    where = read_journal(path, "r", "e1")
    assert where.settle(newest_step=11) == "s10"  # the view of step 11 is the newest: its decision is made again
    assert where.tiers == {1: 1, 3: 0} and where.current_tiers == {1: 1, 3: 0}
    again = read_journal(path, "r", "e1")
    assert again.settle(newest_step=12) == "s11"  # acted on: go on from the state after it


def test_a_record_of_the_wrong_shape_names_the_file_and_the_record(tmp_path):
    path = tmp_path / "a.journal"
    j = _journal(path)
    j.write("target", index="zero", step=12)
    j.close()
    with pytest.raises(JournalError, match=r"a\.journal: record 5\.index"):
        read_journal(path, "r", "e1")


def test_a_journal_written_under_another_config_is_refused_not_resumed(tmp_path):
    from shared.config import Config, decision_digest

    path = tmp_path / "a.journal"
    _journal(path, config=decision_digest(Config())).close()
    assert read_journal(path, "r", "e1", decision_digest(Config())) is not None
    other = Config()
    other.navigation.actions_per_target = 500
    with pytest.raises(JournalError, match="written under config"):
        read_journal(path, "r", "e1", decision_digest(other))
    quiet = Config()
    quiet.bus.request_timeout_s = 3.0  # the bus and the logs are not the decisions
    assert read_journal(path, "r", "e1", decision_digest(quiet)) is not None
