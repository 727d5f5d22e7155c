"""ROS: ROS 1 and ROS 2 bags, ROS 2 MCAP channels, the CDR layouts of their messages."""
