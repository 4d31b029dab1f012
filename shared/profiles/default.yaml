# Ours: the paper's SemaFORR with what we add (FindAWay's local routes through the robot's own
# sensed map, Unwedge's way out of tight spots, a target seen walled off given up early).
# These are the built-in defaults written out (a test keeps the two equal).
advisors:
  sensed_map: true
  tier1: [Unwedge, Victory, AvoidObstacles, NotOpposite, Enforcer, FindAWay, GetOut]
  tier3: [Greedy, ElbowRoom, BigStep, Explorer, GoAround, RegionLeaver, Enter]
