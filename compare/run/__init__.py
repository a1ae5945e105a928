"""Running a scenario: loading it (:mod:`.scenario`), the comparison modes
(:mod:`.modes`), the analytic run (:mod:`.analytic_run`) and the MuJoCo runs against it
(:mod:`.mujoco_run`)."""
