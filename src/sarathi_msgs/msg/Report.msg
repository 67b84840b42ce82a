# The reporter's periodic picture of the whole framework, on /sarathi/report.

uint8 STAGE_IDLE=0
uint8 STAGE_PLANNING=1
uint8 STAGE_TIMING=2
uint8 STAGE_EXECUTING=3

std_msgs/Header header
ComponentStatus[] components
string active_goal_id
uint8 stage
float64 progress                    # 0..1 of the active goal
sensor_msgs/JointState robot_state
JointEstimate estimate
geometry_msgs/PoseStamped tcp_pose
bool fault_active
ErrorCode fault
