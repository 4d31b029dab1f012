"""`semaforr advisors`: the advisors node."""

from __future__ import annotations

import os

from services import console


def cmd_advisors(args) -> int:
    from .node import AdvisorsNode

    cfg = console.config_of(args)
    console.client_bus(cfg, args)
    return console.serve(AdvisorsNode(cfg, args.run, journal=args.journal, resume=args.resume),
                         f"advisors ready: run {args.run}", args.run if args.until_result else "")


def add_commands(c) -> None:
    adv = c.service("advisors", cmd_advisors, "run the advisors node (follows sim/view, answers advisors/advise)",
                    until_result=True)
    adv.add_argument("--journal", default=os.environ.get("SEMAFORR_ADVISORS_JOURNAL", ""),
                     help="write every request answered here first (env SEMAFORR_ADVISORS_JOURNAL)")
    adv.add_argument("--resume", action="store_true", default=bool(os.environ.get("SEMAFORR_RESUME")),
                     help="a restart: answer the journal's requests again over the simulator's views, so the "
                          "advisors' memory is what it was (env SEMAFORR_RESUME)")
