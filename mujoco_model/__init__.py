"""The MuJoCo model of the same hand, generated from the analytic parameter objects.

``build`` writes the MJCF with ``mujoco.MjSpec`` from an :class:`analytic.System` and
:class:`settings.MujocoSettings` (the ε coupling as joint equalities, contact sensors
per link); ``plant`` steps it with the paper's state in and out (``state``), the
kinematic drive's per-step writes (``prescribe``) and the pre-loaded start
(``preload``); ``contacts`` decodes the contact sensors into the paper's forces, slips
and modes; ``manifest`` lists every option and contact parameter in effect;
``polygon`` cuts concave objects into convex pieces.  mujoco_model/README.md derives
the model step by step.
"""
