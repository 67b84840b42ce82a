"""Simulator of the KUKA arm server and the Schunk SDH hand server (MuJoCo, UDP on loopback).

Not a framework component: it stands in for the lab's servers (thesis 5.5.1, 6.3)
and speaks the protocol of ``docs/robots/kuka-protocol.md`` through its own codec
(`wire`), not the robot package's. Pure cores: `profile` (the KUKA-like PTP
motion), `physics` (MuJoCo from the URDF), `servers` (arm and hand servers with
their imperfections), `simulator` (all three, one cycle at a time), `realtime`
(the timed loop); `node` is the thin ROS 2 node ``/sarathi_sim/simulator``.
"""
