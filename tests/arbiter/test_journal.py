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


def test_an_arbiter_restarted_on_the_third_target_has_the_model_the_first_two_taught(tmp_path):
    """The spatial model after two targets, learned again by a fresh Navigator from the episode's
    views, the journal's target boundaries and the skeleton the planner held: the same model."""
    import copy

    from services.advisors.panel import Panel
    from services.arbiter.journal import take_up
    from services.arbiter.run import explore, travel
    from services.arbiter.tasks import Navigator
    from services.planner.core import SkeletonPlanner
    from services.simulator.client import LocalSim
    from services.simulator.core import Simulator
    from shared.config import Config
    from worlds import load_world

    world = load_world("small-office")
    cfg = Config()
    cfg.explorer.minutes = 2.0
    cfg.navigation.actions_per_target = 150
    targets = [(8.709, 6.13), (19.163, 15.5), (6.21, 3.1)]
    ex = explore(world, cfg, 0)
    core = Simulator(world, cfg)
    core.set_state(ex.sim_state)
    sim = LocalSim(core, "r")
    history = [ex.view]
    models, skeletons = {}, {}
    journal = Journal(tmp_path / "j")
    journal.write("begin", run_id="r", episode="e", config="", seed=0, ablation=False,
                  targets=[list(t) for t in targets], explore=list(ex.explore))

    def on_model(m):
        models[m.version], skeletons[m.version] = m, nav.skeleton_update()

    def act(v, a):
        history.append(sim.act(v.step, a))
        return history[-1]

    panel = Panel(cfg, world.bounds, sensed=copy.deepcopy(ex.sensed))
    nav = Navigator(cfg, panel.advise, SkeletonPlanner(cfg.planner), skeleton=ex.final, path=list(ex.path),
                    sensed=panel.sensed, run_id="r", bounds=world.bounds, on_model=on_model)
    travel(world, cfg, nav, ex.view, targets, act, ex.explore, 0.0, 0, False,
           journal=lambda kind, **f: journal.write(kind, **f))
    journal.close()
    assert set(models) == {1, 2, 3}
    # cut the journal and the episode a few steps into the third target
    cut = tmp_path / "cut"
    kept = Journal(cut)
    from shared.journal import records
    for rec in records(tmp_path / "j"):
        kind = rec.pop("t")
        kept.write(kind, **rec)
        if kind == "target" and rec["index"] == 2:
            break
    kept.close()
    where = read_journal(cut, "r", "e")
    began = where.current[1]
    views = history[:began - history[0].step + 4]
    again = Navigator(cfg, lambda req, view: None, SkeletonPlanner(cfg.planner), skeleton=skeletons[2], path=[],
                      run_id="r", bounds=world.bounds)
    take_up(again, where, views, targets)
    m, want = again.model, models[2]
    assert want.exits and len(want.trails) == 2
    assert m.version == 2 and m.skeleton_version == want.skeleton_version
    assert m.exits == want.exits and m.doors == want.doors and m.trails == want.trails
    assert (m.conveyors.counts == want.conveyors.counts).all()
