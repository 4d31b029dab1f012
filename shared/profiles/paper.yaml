# The paper's navigator: SemaFORR as Korpan and Epstein describe it, to reproduce their result.
#   semaforr run WORLD --targets T --profile paper      semaforr config --profile paper
# Tier 1 as the paper describes (IV) with the authors' rescues; tier 2 the skeleton planner (always);
# tier 3 the authors' voters, all weight 1. No FindAWay and no Unwedge (ours), and no sensed metric
# map: the robot keeps only its spatial model. The paper's body and laser are the defaults
# (0.8 m wide, 660 beams 1/3 degree apart, 25 m); the authors' Menge scenes simulate a body of
# radius 0.1 m instead: add --set robot.body_width_m=0.2 for that.
advisors:
  sensed_map: false
  tier1: [Victory, AvoidObstacles, NotOpposite, Enforcer, GetOut]
  tier3: [Greedy, ElbowRoom, BigStep, Explorer, GoAround, RegionLeaver, Enter]
