# The paper's navigator: SemaFORR as Korpan and Epstein describe it, to reproduce their result.
#   semaforr run WORLD --targets T --profile paper      semaforr config --profile paper
# Tier 1 as the paper describes (IV) with the authors' rescues (BehindYou, Doorway, GetOut); tier 2 the skeleton planner (always);
# tier 3 the authors' voters, all weight 1. No FindAWay and no Unwedge (ours), and no sensed metric
# map: the robot keeps only its spatial model. The paper's body and laser are the defaults
# (0.8 m wide, 660 beams 1/3 degree apart, 25 m); the authors' Menge scenes simulate a body of
# radius 0.1 m instead: add --set robot.body_width_m=0.2 for that.
# BehindYou and Doorway (the authors' rescues) come before Enforcer, or its mandate would always
# win first; the model-based voters read the spatial model learned in travel (shared/spatial.py).
advisors:
  sensed_map: false
  voters_aim_at: waypoint  # the authors' voters read Task::getX/getY: the plan's current waypoint while a plan is active
  # Victory, Enforcer and GetOut head for a point as AgentState::moveTowards does: the largest rotation short of the
  # bearing (never past it, into a correction NotOpposite forbids) and the longest move the vetoes so far leave
  steer: authors
  # AvoidObstacles as the authors' code rules: a forward move must clear the nearest hit within 30 degrees
  # of the heading by 0.1 m (AgentState::maxForwardAction), a turn must face 0.1 m of laser
  # GetOut as the authors' Tier1Advisor::advisorGetOut: confined (within 1 m for 10 decisions, one more per 50
  # the task has taken), four quarter turns right, then back along the robot's trail past the first position
  # its last four views do not see; its decisions stand against the vetoes where the body can make them
  # Enforcer holds the waypoint it turned toward while the robot turns in place (ours: a plan that bends round the
  # robot had it turn toward each later waypoint the 220-degree laser brought into sight, round and round); GetOut,
  # after a retrace that got nowhere, leaves one confinement window to the others (ours, retrace_yields)
  tier1: [Victory, {name: AvoidObstacles, params: {rule: laser}}, NotOpposite, BehindYou, Doorway,
          {name: Enforcer, params: {hold_while_turning: true}},
          {name: GetOut, params: {retrace: true, confined_every: 50}}]
  tier3: [Greedy, ElbowRoom, BigStep, Explorer, GoAround, RegionLeaver, Enter,
          UnlikelyField, UnlikelyFieldRotation, ConveyLinear, ConveyRotation,
          TrailerLinear, TrailerRotation, LeastAngle, LeastAngleRotation]
navigation:
  placeholder_first: true  # V: 40 targets; the authors' lists begin with `1 1`, the task their code explores
                           # under and drops when HLC ends (see `semaforr config`, navigation.placeholder_first)
  stall_decisions: 0  # no retrace of a stalled target (ours, services/arbiter/stall.py): the authors' GetOut is the rescue
  travel_regions: replace  # the authors' code: a travel circle replaces smaller overlapping ones, or is dropped
  conveyors_from_reached_only: true  # the authors' code fills the conveyor grid only from targets reached
  sensed_route: false  # no way through a sensed map (ours, services/arbiter/shortcut.py): the paper plans on the skeleton
  plan_ends: rules  # IV's endpoint rules (contains, visible, score), not the sensed map's ways to the regions (ours)
explorer:
  # V: HLC's parameters are set for Freight ("moves of 0.8 m to match Freight's size"); its stretches are the ones
  # a 0.8 m body would find clear, whatever body is simulated (--set robot.body_width_m=0.2 for the Menge scenes')
  stretch_body_width_m: 0.8
planner:
  edge_midpoint: path  # IV: "the midpoint on the path between the regions"
  # IV: "a region with visibility, where a view associated with that region is able to detect the target":
  # every view taken inside the region, as the authors' FORRRegion keeps them (services/explorer/visibility.py)
  region_visibility: views
