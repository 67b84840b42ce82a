"""The robot-agnostic robot model (thesis 5.5): any URDF robot, its joint groups and kinematics.

- `interface`: the robot plugin interface (group ``sarathi.robots``) and `RobotDescription`;
- `urdf`: a `RobotDescription` from any URDF file;
- `semantic`: joint groups (planning group, held joints) as SRDF, published with the URDF;
- `kinematics`, `poses`, `targets`, `safety`: FK/IK, pose conversion, goal checking, set-point checks;
- `limits`: joint limits from the URDF and the acceleration rule, for timing and interpolation;
- `describe`: a robot plugin's description without a running system (for tools);
- `mock`: a robot without hardware (set-points become the state), for any URDF;
- `node`: the generic Robot component (components follow its model with `sarathi_core.ros.robot_model`).

Nothing here knows one robot: a robot package (e.g. ``sarathi_robot_kuka``) brings a plugin.
"""
