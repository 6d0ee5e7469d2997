"""ROS 1 side of the control link (runs under the system python with rospy)."""
