"""`semaforr robot`: a ROS 2 robot in the simulator's place (`sim/*` keys), over Zenoh."""
