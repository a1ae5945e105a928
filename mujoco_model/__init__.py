"""The MuJoCo model of the same hand, generated from the analytic parameter objects.

Built in a later issue (MJCF via mujoco.MjSpec, ε coupling by equality constraints).
"""
