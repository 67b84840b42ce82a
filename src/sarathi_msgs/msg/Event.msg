# Something that happened in a component, on /sarathi/events.

uint8 DEBUG=0
uint8 INFO=1
uint8 WARN=2
uint8 ERROR=3
uint8 CRITICAL=4                  # stops motion (event processor raises a fault)

std_msgs/Header header
string source                       # node that raised it, e.g. /sarathi/robot
uint8 severity
string type                         # short snake_case kind, e.g. plugin_loaded, link_lost
ErrorCode error                     # code, message and hint (code SUCCESS for plain events)
diagnostic_msgs/KeyValue[] data
