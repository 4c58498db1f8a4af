"""Exports of a design for other tools: self-contained C of its kinematics (``c``), a MuJoCo
model (``mjcf``, with its actuator dynamics in ``mjcf_dynamics``) and a URDF tree with named
loop-closure frames (``urdf``)."""
