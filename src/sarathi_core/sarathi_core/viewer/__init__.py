"""The viewer component (thesis 6.1.1, Parth): the robot, the scene and the planned path in a browser.

`robot` (a URDF's visuals as meshes, posed by forward kinematics), `scene` (the planning scene's
obstacles as meshes), `panel` (the side panel's text) and `page` (the viser page) are pure;
`node` is the component. User guide: docs/viewer.md.
"""
