"""Tasks: targets reached or failed in bounded actions, the next starting from the final pose, and
the skeleton growing during travel."""


from services.arbiter.run import run_task
from shared.config import Config
from worlds import load_world


def quick(minutes=2.0, per_target=200) -> Config:
    cfg = Config()
    cfg.explorer.minutes = minutes
    cfg.navigation.actions_per_target = per_target
    return cfg


def test_an_unreachable_target_fails_in_bounded_actions_and_the_next_one_starts():
    world = load_world("corridor")
    cfg = quick(per_target=60)
    reachable = world.targets[next(iter(world.targets))][0]
    result = run_task(world, cfg, [(-50.0, -50.0), reachable], seed=0)
    first, second = result["per_target"]
    # off the map: the sensed map shows no way there, so it is given up before the budget runs out
    assert not first["reached"] and first["actions"] <= 60 and "no way to the target" in first["reason"]
    assert second["reached"]  # the task went on from where the first target was given up
    assert result["targets_total"] == 2


def test_a_short_task_in_a_small_office_reaches_its_targets_and_the_skeleton_grows():
    world = load_world("small-office")
    cfg = quick(minutes=3.0, per_target=300)
    targets = world.targets[next(iter(world.targets))][:4]
    result = run_task(world, cfg, targets, seed=0)
    assert result["targets_reached"] >= 3
    assert result["skeleton"]["vertices"] > 0 and result["coverage_final"] >= result["coverage_initial"]
    assert 0.0 <= result["heuristic_fraction"] <= 1.0


def test_semaforr_a_starts_with_no_skeleton():
    world = load_world("small-office")
    cfg = quick(per_target=300)
    targets = world.targets[next(iter(world.targets))][:2]
    result = run_task(world, cfg, targets, seed=0, ablation=True)
    assert result["exploration_time_s"] == 0.0 and result["coverage_initial"] == 0.0
    assert result["skeleton"]["vertices"] > 0  # learned during travel


def test_the_same_seed_gives_the_same_run():
    world = load_world("corridor")
    cfg = quick(minutes=1.0, per_target=150)
    targets = world.targets[next(iter(world.targets))][:2]
    a, b = (run_task(world, cfg, targets, seed=3) for _ in range(2))
    for timing in ("wall_time_s", "planning_time_s", "decision_ms", "plan_ms", "skeleton_update_ms", "learn_ms"):
        a.pop(timing), b.pop(timing)
    assert a == b


def test_a_run_started_from_a_kept_exploration_is_the_run_it_would_have_been():
    from services.arbiter.run import explore

    world = load_world("small-office")
    cfg = quick(minutes=2.0, per_target=200)
    targets = world.targets[next(iter(world.targets))][:3]
    fresh = run_task(world, cfg, targets, seed=3)
    kept = explore(world, cfg, seed=3)
    first = run_task(world, cfg, targets, seed=3, explored=kept)
    second = run_task(world, cfg, targets, seed=3, explored=kept)  # the kept one was not changed by the first
    for run in (first, second):
        assert run["trajectory_sha256"] == fresh["trajectory_sha256"]
        assert run["per_target"] == fresh["per_target"] and run["final_pose"] == fresh["final_pose"]
        assert run["exploration_time_s"] == fresh["exploration_time_s"] > 0
