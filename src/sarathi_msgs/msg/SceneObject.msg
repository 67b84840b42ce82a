# An obstacle: primitives and meshes with poses relative to the object's pose,
# like moveit_msgs/CollisionObject. Units: m, rad.
std_msgs/Header header              # frame of pose; empty = the robot's base frame
string id
geometry_msgs/Pose pose
shape_msgs/SolidPrimitive[] primitives
geometry_msgs/Pose[] primitive_poses
shape_msgs/Mesh[] meshes
geometry_msgs/Pose[] mesh_poses
string[] mesh_uris                  # optional source files of the meshes (STL/OBJ)
bool visual_only                    # true: shown, never checked (Inventor shapes without __triangulate__)
