# A position the robot must attain, in joint space or as a pose of a named link.
# A path through key points passes through every one of them in order (thesis 5.4).

uint8 JOINT=0
uint8 CARTESIAN=1
uint8 type

# JOINT: positions in rad (revolute) or m (prismatic). joint_names may be empty,
# then positions are the robot's active joints in their declared order.
string[] joint_names
float64[] positions

# CARTESIAN: the pose of link_name (empty = the robot's tip link) in pose.header.frame_id
# (empty = the robot's base frame). Reached through inverse kinematics.
string link_name
geometry_msgs/PoseStamped pose

# Tolerances for reaching this key point; 0 means the component's default.
float64 position_tolerance          # rad for JOINT, m for CARTESIAN
float64 orientation_tolerance       # rad, CARTESIAN only
