# A cage around the arm, like thesis figure 6.3: the robot base at the origin, thin
# vertical bars (radius 10 mm, 0.25 m apart) on a 2 m x 2 m square, 1.6 m high, with
# corner posts and a frame at the top and the bottom. The KR5's wrist point reaches
# 0.855 m from the base axis (the flange 0.935 m): the arm moves freely inside, the
# hand can touch the bars.
# A heavy load for the collision checker (thesis 6.2). Metres, radians.
version: 1
description: cage of thin bars around the robot (thesis figure 6.3)
robot:
  pose: {xyz: [0, 0, 0]}
obstacles:
  - id: cage_bars_front
    parts:
      - {pose: {xyz: [1, -0.75, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [1, -0.5, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [1, -0.25, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [1, 0, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [1, 0.25, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [1, 0.5, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [1, 0.75, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
  - id: cage_bars_back
    parts:
      - {pose: {xyz: [-1, -0.75, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [-1, -0.5, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [-1, -0.25, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [-1, 0, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [-1, 0.25, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [-1, 0.5, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [-1, 0.75, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
  - id: cage_bars_left
    parts:
      - {pose: {xyz: [-0.75, 1, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [-0.5, 1, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [-0.25, 1, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [0, 1, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [0.25, 1, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [0.5, 1, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [0.75, 1, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
  - id: cage_bars_right
    parts:
      - {pose: {xyz: [-0.75, -1, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [-0.5, -1, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [-0.25, -1, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [0, -1, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [0.25, -1, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [0.5, -1, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
      - {pose: {xyz: [0.75, -1, 0.8]}, cylinder: {radius: 0.01, height: 1.6}}
  - id: cage_posts
    parts:
      - {pose: {xyz: [1, 1, 0.8]}, box: [0.04, 0.04, 1.6]}
      - {pose: {xyz: [1, -1, 0.8]}, box: [0.04, 0.04, 1.6]}
      - {pose: {xyz: [-1, 1, 0.8]}, box: [0.04, 0.04, 1.6]}
      - {pose: {xyz: [-1, -1, 0.8]}, box: [0.04, 0.04, 1.6]}
  - id: cage_frame_top
    parts:
      - {pose: {xyz: [1, 0, 1.58]}, box: [0.04, 2.04, 0.04]}
      - {pose: {xyz: [-1, 0, 1.58]}, box: [0.04, 2.04, 0.04]}
      - {pose: {xyz: [0, 1, 1.58]}, box: [1.96, 0.04, 0.04]}
      - {pose: {xyz: [0, -1, 1.58]}, box: [1.96, 0.04, 0.04]}
  - id: cage_frame_bottom
    parts:
      - {pose: {xyz: [1, 0, 0.02]}, box: [0.04, 2.04, 0.04]}
      - {pose: {xyz: [-1, 0, 0.02]}, box: [0.04, 2.04, 0.04]}
      - {pose: {xyz: [0, 1, 0.02]}, box: [1.96, 0.04, 0.04]}
      - {pose: {xyz: [0, -1, 0.02]}, box: [1.96, 0.04, 0.04]}
