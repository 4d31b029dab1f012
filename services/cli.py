"""The `semaforr` command line: it gathers each module's subcommands, parses and dispatches.

    semaforr up                      the main job: all five services as processes, explore then a task
    semaforr simulator|explorer|planner|advisors|arbiter   one service's node alone
    semaforr wander                  drive a running simulator with the scripted wall-follower
    semaforr robot                   a ROS 2 robot in the simulator's place (/scan, /odom in; /cmd_vel out)
    semaforr explore WORLD           HLC exploration: JSON, PNG like the paper's Figures 3-4, .rrd
    semaforr run WORLD --targets T   explore, then reach a task's targets (--transport local|zenoh)
    semaforr experiment WORLD ...    SemaFORR vs SemaFORR-A over tasks and repetitions (resumable)
    semaforr report DIR              an experiment's tables, from its run files
    semaforr explain WORLD --from X,Y --to X,Y   a plan said as directions
    semaforr record|replay|rrd       recordings of the bus (MCAP) and Rerun files from them
    semaforr router                  a Zenoh router (stands in for the eclipse/zenoh image)
    semaforr world list|show|info|reach   the worlds
    semaforr bench sim|explore|plan|decide|all|faults|fuzz   benchmarks that print figures
    semaforr config                  every parameter, its value and its paper section

Every command takes `--config FILE.yaml` and `--set section.field=value` (repeatable), before or
after the subcommand. The commands live beside what they run: `services/<name>/commands.py`,
`worlds/commands.py` and `services/commands.py` (the whole system). Nothing imports this module.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

# the modules that contribute subcommands, each with `add_commands(commands)`, in --help order
COMMAND_MODULES = ("services.commands", "services.simulator.commands", "services.explorer.commands",
                   "services.arbiter.commands", "services.experiment.commands", "services.planner.commands",
                   "services.advisors.commands", "services.recorder.commands", "services.robot.commands",
                   "worlds.commands")


class Commands:
    """What a module's `add_commands` is given: ways to add a subcommand, a service (with the
    flags every service takes) or a benchmark (`semaforr bench NAME`)."""

    def __init__(self, sub, common):
        self.sub, self.common = sub, common
        self.bench_sub = None

    def command(self, name: str, func, help_text: str, under=None):
        p = (under or self.sub).add_parser(name, parents=[self.common], help=help_text)
        if func is not None:
            p.set_defaults(func=func)
        return p

    def service(self, name: str, func, help_text: str, until_result: bool = False):
        from services.console import add_service

        return add_service(self.sub, self.common, name, func, help_text, until_result)

    def bench(self, name: str, func, help_text: str):
        if self.bench_sub is None:
            bench = self.command("bench", None, "benchmarks that print figures")
            self.bench_sub = bench.add_subparsers(dest="bench_command", required=True)
        return self.command(name, func, help_text, under=self.bench_sub)


def build_parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--config", help="YAML file of parameters (see `semaforr config`)")
    common.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="override one parameter, e.g. --set laser.beams=360 (repeatable)")
    common.add_argument("--profile", help="a shipped preset under the config: paper (the paper's SemaFORR) or "
                                          "default (ours); see `semaforr config --profile paper`")
    common.add_argument("--start", metavar="X,Y[,THETA]", default=None,
                        help="start the robot here (metres, radians; world frame) instead of at the world's own start "
                             "(the same as --set sim.start=[X,Y,THETA])")
    common.add_argument("--noise", choices=["none", "realistic"],
                        help="a named set of laser and motion faults, set before any --set (realistic: 3 cm "
                             "range noise + 0.5%% of the distance, 1%% dropouts, 0.1%% spurious short beams, "
                             "0.001 rad jitter, 5%% motion and 0.03 rad turn noise; see `semaforr config --noise "
                             "realistic`)")
    common.add_argument("-v", "--verbose", action="store_true")

    # The top level takes --config and --set too, under their own names: a subcommand's parser
    # would otherwise overwrite them with its defaults (argparse copies every default it has).
    p = argparse.ArgumentParser(prog="semaforr", description=__doc__.split("\n")[0])
    p.add_argument("--config", dest="config_before", default=None, metavar="FILE", help="YAML file of parameters")
    p.add_argument("--set", dest="set_before", action="append", metavar="KEY=VALUE", default=[],
                   help="override one parameter (repeatable; also after the subcommand)")
    p.add_argument("--profile", dest="profile_before", default=None, metavar="NAME", help="paper or default")
    p.add_argument("--noise", dest="noise_before", default=None, metavar="NAME", help="none or realistic")
    p.add_argument("-v", "--verbose", dest="verbose_before", action="store_true")
    sub = p.add_subparsers(dest="command", required=True)
    commands = Commands(sub, common)
    for name in COMMAND_MODULES:
        importlib.import_module(name).add_commands(commands)
    return p


def main(argv: list[str] | None = None) -> int:
    from shared import cpus

    try:  # first, before numpy or Zenoh start a thread: each thread they start inherits it
        cpus.apply()
    except cpus.PlacementError as exc:
        print(f"semaforr: error: {exc}", file=sys.stderr)
        return 2
    from shared.config import ConfigError, noise_overrides
    from worlds import WorldError

    parser = build_parser()
    args = parser.parse_args(argv)
    if args.config_before and getattr(args, "config", None) and args.config_before != args.config:
        parser.error("--config is given twice (before and after the subcommand)")
    args.config = getattr(args, "config", None) or args.config_before
    args.profile = getattr(args, "profile", None) or args.profile_before
    args.noise = getattr(args, "noise", None) or args.noise_before
    try:
        args.set = [*noise_overrides(args.noise), *args.set_before, *(getattr(args, "set", None) or [])]
    except ConfigError as exc:
        parser.error(str(exc))
    if getattr(args, "start", None):  # a --set like any other, so the services this command starts get it too
        args.set.append(f"sim.start=[{args.start}]")
    args.verbose = getattr(args, "verbose", False) or args.verbose_before
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        format="%(asctime)s %(name)s %(levelname)s %(message)s", stream=sys.stderr)
    try:
        return args.func(args)
    except (ConfigError, WorldError) as exc:
        print(f"semaforr: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
