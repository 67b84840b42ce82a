# A change to the planning scene while running, on /sarathi/scene_updates.
uint8 ADD=0                       # add (or replace an object with the same id)
uint8 MOVE=1                      # new pose for an existing object
uint8 REMOVE=2
uint8 CLEAR=3                     # remove every obstacle

std_msgs/Header header
uint8 operation
SceneObject object
uint64 revision                     # scene revision after the change (set by the planner)
