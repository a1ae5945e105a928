"""The comparison modes, by name (no heavy imports: the CLI lists them)."""

MODES = ("kinematic", "kinematic-rigid", "replay", "closed-loop")
#: The comparison modes whose MuJoCo fingers follow the analytic θ(t), and what each
#: drive is (named in the summary and the report).
DRIVES = {
    "kinematic": "upper joints pinned to the analytic θ(t); each link's contact face on a "
    "normal-only pad (mass MujocoSettings.pad_mass) put back on the face before every "
    "step: MuJoCo's sliding contact may move it along the normal within a step",
    "kinematic-rigid": "upper joints pinned to the analytic θ(t); contact faces fixed to the links",
}
#: The modes whose MuJoCo fingers follow the analytic θ(t).
KINEMATIC = tuple(DRIVES)
#: The modes the convergence study runs by default (compare.converge): both kinematic
#: drives and the open-loop replay.
STUDY_MODES = ("kinematic", "kinematic-rigid", "replay")
