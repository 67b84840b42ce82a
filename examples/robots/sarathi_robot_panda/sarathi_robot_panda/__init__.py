"""The Franka Emika Panda for Sarathi: a robot plugin (``panda`` in ``sarathi.robots``) that needs
nothing but ``sarathi_core`` and example-robot-data's URDF."""
