"""Simulator of the KUKA arm server and the Schunk SDH hand server (MuJoCo, UDP on loopback).

Not a framework component: it stands in for the lab's servers. The simulator
itself arrives with the robot and simulator issue.
"""
