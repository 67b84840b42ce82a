# How the robot follows the trajectory being executed: the motion controller
# publishes it on /sarathi/tracking (every few control cycles); the sequencer watches it.
std_msgs/Header header
string goal_id                      # the ExecutePath goal, hex
string controller                   # the plugin that moves the robot
string[] joint_names                # active joints
float64 trajectory_time             # s along the trajectory (time-invariant control: path progress x duration)
float64 progress                    # 0..1 along the path
float64 speed_factor                # 1 = as timed; < 1 slowed by the sequencer, 0 = paused
float64 lag                         # s the robot is late on the trajectory (tracking: the clock waits for it)
float64 clock_rate                  # 0..1: the trajectory clock's rate, slowed while the robot is late
float64[] desired                   # rad
float64[] actual                    # rad (the estimate the controller uses)
float64 tracking_error              # rad, largest over the joints
uint32 set_point_index
