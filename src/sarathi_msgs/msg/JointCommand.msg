# A set-point for the robot's active joints, streamed by a controller to the robot
# component on /sarathi/robot/command. The robot component checks every command
# against the joint position, velocity and acceleration limits before it reaches the robot.
uint8 PTP=0                         # go to `positions` at most at `velocities`; a new command replaces it
uint8 STREAM=1                      # `positions` is the set-point of the next interpolation cycle
                                    # (RSI-like); `velocities`/`accelerations` are its desired
                                    # derivatives (feed-forward, checked against the limits)
std_msgs/Header header
uint8 mode
string[] joint_names                # empty = every active joint, in the robot's order
float64[] positions                 # rad
float64[] velocities                # rad/s (PTP: the largest speed per joint, > 0)
float64[] accelerations             # rad/s^2 (PTP: > 0; empty = the robot's own limits)
uint64 sequence                     # increases with every command of one motion
