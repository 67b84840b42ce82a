# The one error code of the framework, in the spirit of moveit_msgs/MoveItErrorCodes.
# Every result carries one: a code, a message saying what went wrong and a hint
# saying how to put it right. val == SUCCESS means the request succeeded.

int32 UNDEFINED=0
int32 SUCCESS=1
int32 FAILURE=99999

# The request itself
int32 INVALID_REQUEST=-1          # malformed or inconsistent fields
int32 INVALID_JOINT_NAMES=-2      # a joint name the robot does not have
int32 INVALID_JOINT_VALUES=-3     # NaN, infinite, or wrong number of values
int32 JOINT_LIMITS_VIOLATED=-4    # a position, velocity or acceleration beyond the limits
int32 INVALID_LINK_NAME=-5        # a link name the robot does not have
int32 INVALID_FRAME=-6            # a frame id that is neither the base frame nor a link
int32 INVALID_SCENE=-7            # a scene file or object that cannot be read
int32 INVALID_PARAMETER=-8        # a parameter name, type or value that is not accepted

# The component
int32 NOT_READY=-20               # the component is not active (wrong lifecycle state)
int32 NOT_AVAILABLE=-21           # the capability is not provided by the loaded plugin
int32 UNKNOWN_PLUGIN=-22          # no plugin of that name is installed
int32 PLUGIN_LOAD_FAILED=-23      # the plugin is installed but failed to load or is incompatible
int32 BUSY=-24                    # the component is serving another goal
int32 TIMEOUT=-25
int32 CANCELLED=-26               # cancelled by the client
int32 PREEMPTED=-27               # replaced by a newer goal
int32 COMPONENT_CRASHED=-28       # a component the request depended on died
int32 FAULT_ACTIVE=-29            # a fault is latched; reset it first

# Planning
int32 PLANNING_FAILED=-40
int32 NO_IK_SOLUTION=-41
int32 START_STATE_IN_COLLISION=-42
int32 GOAL_IN_COLLISION=-43
int32 PATH_IN_COLLISION=-44
int32 SCENE_CHANGED=-45
int32 UNREACHABLE=-46

# Timing
int32 TRAJECTORY_GENERATION_FAILED=-60

# Control and robot
int32 CONTROL_FAILED=-80
int32 TRACKING_ERROR=-81          # the robot left the trajectory beyond the tolerance
int32 ROBOT_STUCK=-82
int32 GRIPPER_MOVED=-83           # a passive joint moved during an arm motion
int32 COMMUNICATION_LOST=-84      # the link to the robot server is down
int32 ROBOT_ERROR=-85             # the robot server reported an error
int32 GOAL_TOLERANCE_VIOLATED=-86

int32 val
string message
string hint
