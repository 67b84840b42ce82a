# What one framework component is doing, as get_status and the reporter show it.

uint8 IDLE=0                      # ready, nothing to do
uint8 BUSY=1                      # serving a goal
uint8 ERROR=2                     # last_error says what is wrong
uint8 INACTIVE=3                  # not active (see lifecycle_state)

string name                         # node name, e.g. path_planner
string node                         # fully qualified, e.g. /sarathi/path_planner
builtin_interfaces/Time stamp
lifecycle_msgs/State lifecycle_state
string plugin_group                 # entry-point group, empty if the component has none
string plugin                       # the plugin that is loaded (or asked for)
string plugin_version
bool plugin_loaded
string[] available_plugins
uint8 activity
string activity_detail              # e.g. "planning key point 2 of 3"
string active_goal_id
ErrorCode last_error
diagnostic_msgs/KeyValue[] values   # component-specific figures
