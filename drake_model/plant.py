"""The Drake plant: the paper's state in and out, stepping, and contact readings in
the paper's terms (as :mod:`mujoco_model.plant` for MuJoCo).

Contact forces are the force *on the object* in the link's (l̂_i, m̂_i) frame, slip is
``(v_object − v_link)·l̂_i`` at the contact point, and the mode follows the same
thresholds as MuJoCo's readings (:class:`mujoco_model.contacts.ModeThresholds`), so that
the comparison reads both engines alike.
"""

from __future__ import annotations

import numpy as np

from analytic.contact import MODE_NAMES
from analytic.system import System
from drake_model.build import FINGER_JOINTS, DrakeModel, _pydrake, build
from drake_model.settings import DrakeSettings
from mujoco_model.contacts import ModeThresholds, _in_link_frame, _mode_codes
from mujoco_model.plant import PlantError
from mujoco_model.state import PlantState

_MODE_NAMES = np.array(MODE_NAMES)


#: The per-step readout of each finger's force (the no-force share between samples)
#: reads every READOUT_STRIDE-th step: the readout is Python, and at every step it was
#: ~45 % of a run (tests/benchmarks/bench_drake.py); a held contact reads 0 % either
#: way, an opening one's share is estimated from 10 of every 100 steps a sample.
READOUT_STRIDE = 10


class DrakePlant:
    """A Drake diagram of ``system`` with the paper's state in and out.

    ``torque``: the open-loop τ(t) samples a replay runs (``(t, tau)``, and ``noise``
    on them: :func:`drake_model.build.build`); None: τ is set by :meth:`set_torque`
    (the closed loop).  ``choice``: how the settings were chosen (recorded in the
    manifest)."""

    def __init__(
        self,
        system: System,
        settings: DrakeSettings | None = None,
        torque=None,
        choice=None,
        noise=None,
    ):
        pd = _pydrake()
        self.choice = choice
        self.system, self.settings = system, settings or DrakeSettings()
        self.thresholds = ModeThresholds()
        self.model: DrakeModel = build(system, self.settings, torque, noise)
        self.context = self.model.diagram.CreateDefaultContext()
        self.plant = self.model.plant
        self.pc = self.plant.GetMyMutableContextFromRoot(self.context)
        self._open_loop = torque is not None
        if not self._open_loop:
            self.model.diagram.get_input_port(0).FixValue(self.context, np.zeros(2))
        self.simulator = pd.Simulator(self.model.diagram, self.context)
        self._bodies = {
            name: self.plant.GetBodyByName(name) for pair in FINGER_JOINTS for name in pair
        }
        self._object = self.plant.GetBodyByName("object")

    @property
    def timestep(self) -> float:
        """Drake's discrete step, s."""
        return float(self.settings.timestep)

    def manifest(self) -> dict:
        """Drake's version and settings, the contact model and its solver (attach to
        outputs)."""
        import dataclasses
        from importlib import metadata

        return {
            "drake_version": metadata.version("drake"),
            "settings": dataclasses.asdict(self.settings),
            "contact_model": "point",
            "discrete_contact_approximation": self.settings.approximation,
            "geometry_stiffness_N_per_m": 2.0 * self.settings.stiffness,
            "coupling": "coupler constraint q_lower = ε q_upper",
            "choice": self.choice,
        }

    # ------------------------------------------------------------------ state
    def set_state(self, theta, dtheta, c, psi, v=(0.0, 0.0), dpsi=0.0, t: float = 0.0):
        """Write the paper's state (lower joints at εθ, εθ̇) at time ``t``."""
        eps = self.system.hand.epsilon
        q, u = np.zeros(7), np.zeros(7)
        for i, (upper, lower) in enumerate(FINGER_JOINTS):
            q[self.model.joints[upper].position_start()] = theta[i]
            q[self.model.joints[lower].position_start()] = eps * theta[i]
            u[self.model.joints[upper].velocity_start()] = dtheta[i]
            u[self.model.joints[lower].velocity_start()] = eps * dtheta[i]
        o = self.model.object_joint
        q[o.position_start() : o.position_start() + 3] = [c[0], c[1], psi]
        u[o.velocity_start() : o.velocity_start() + 3] = [v[0], v[1], dpsi]
        self.context.SetTime(t)
        self.plant.SetPositions(self.pc, q)
        self.plant.SetVelocities(self.pc, u)

    def state(self) -> PlantState:
        q, u = self.plant.GetPositions(self.pc), self.plant.GetVelocities(self.pc)
        j, o = self.model.joints, self.model.object_joint.position_start()
        ou = self.model.object_joint.velocity_start()
        up = [j[a].position_start() for a, _ in FINGER_JOINTS]
        lo = [j[b].position_start() for _, b in FINGER_JOINTS]
        theta = q[up]
        return PlantState(
            t=float(self.context.get_time()),
            theta=theta,
            dtheta=u[[j[a].velocity_start() for a, _ in FINGER_JOINTS]],
            c=q[o : o + 2].copy(),
            v=u[ou : ou + 2].copy(),
            psi=float(q[o + 2]),
            dpsi=float(u[ou + 2]),
            coupling=q[lo] - self.system.hand.epsilon * theta,
        )

    def set_torque(self, tau) -> None:
        """τ from now on (closed loop: held until the next call)."""
        self.model.diagram.get_input_port(0).FixValue(self.context, np.asarray(tau, dtype=float))

    # --------------------------------------------------------------- contacts
    def _pairs(self):
        """(finger, link, force on the object (2,), point (2,), normal link → object
        (2,), depth) of each link–object point pair of the last step."""
        results = self.plant.get_contact_results_output_port().Eval(self.pc)
        links = self.model.link_geometry
        for k in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(k)
            pair = info.point_pair()
            f = np.asarray(info.contact_force())[:2]  # on body B
            n = np.asarray(pair.nhat_BA_W)[:2]  # from B into A
            if pair.id_A in links:  # A the link, B the object
                finger, link = links[pair.id_A]
                force, normal = f, -n
            elif pair.id_B in links:
                finger, link = links[pair.id_B]
                force, normal = -f, n
            else:
                continue
            yield finger, link, force, np.asarray(info.contact_point())[:2], normal, pair.depth

    def forces_now(self) -> np.ndarray:
        """(2,) each finger's largest normal force on the object of the last step, N
        (the per-step check of a contact's force)."""
        out = np.zeros(2)
        for finger, _, force, _, normal, _ in self._pairs():
            out[finger] = max(out[finger], float(force @ normal))
        return out

    def contacts(self) -> dict:
        """Each finger's contact of the last step in the paper's terms: (2,) arrays
        ``link`` (−1 none, 0 upper, 1 lower), ``f_l, f_m`` (N), ``slip`` (m/s),
        ``normal_speed`` (object w.r.t. link along the normal, + separating, m/s),
        ``penetration`` (m), ``mode`` and (2, 2) ``point`` (the force-weighted
        centroid of the finger's pairs on its chosen link; NaN without).  The finger's
        link is the one carrying more normal force."""
        F = np.zeros((2, 2, 2))
        FN = np.zeros((2, 2))
        moment = np.zeros((2, 2, 2))
        depth = np.zeros((2, 2))
        normal = np.full((2, 2, 2), np.nan)
        found = np.zeros((2, 2), bool)
        for finger, link, force, point, n, d in self._pairs():
            fn = float(force @ n)
            F[finger, link] += force
            FN[finger, link] += fn
            moment[finger, link] += max(fn, 0.0) * point
            depth[finger, link] = max(depth[finger, link], d)
            normal[finger, link] = n
            found[finger, link] = True
        lower = (FN[:, 1] > FN[:, 0]) & found[:, 1] | (~found[:, 0] & found[:, 1])
        k = lower.astype(int)
        rows = np.arange(2)
        has = found.any(1)
        Fs, FNs, nrm = F[rows, k], FN[rows, k], normal[rows, k]
        point = np.where(
            (FNs > 0)[:, None], moment[rows, k] / np.where(FNs > 0, FNs, 1.0)[:, None], np.nan
        )
        v_rel = np.zeros((2, 2))
        for i in (0, 1):
            if has[i] and np.all(np.isfinite(point[i])):
                v_rel[i] = self._relative_velocity(i, int(k[i]), point[i])
        st = self.state()
        f_l, f_m, slip = _in_link_frame(
            self.system.hand, st.theta[None], lower[None], Fs[None], v_rel[None]
        )
        code = _mode_codes(
            f_l,
            f_m,
            slip,
            Fs[None],
            np.nan_to_num(nrm)[None],
            has[None],
            self.system.mu,
            self.thresholds,
        )[0]
        return {
            "link": np.where(has, k, -1),
            "f_l": np.where(has, f_l[0], 0.0),
            "f_m": np.where(has, f_m[0], 0.0),
            "slip": np.where(has, slip[0], 0.0),
            "normal_speed": np.where(has, (v_rel * np.nan_to_num(nrm)).sum(-1), 0.0),
            "penetration": np.where(has, depth[rows, k], 0.0),
            "point": point,
            "mode": _MODE_NAMES[code],
        }

    def _relative_velocity(self, finger: int, link: int, p) -> np.ndarray:
        """(v_object − v_link) at the world point ``p`` (2,), m/s."""

        def at(body):
            V = self.plant.EvalBodySpatialVelocityInWorld(self.pc, body)
            X = self.plant.EvalBodyPoseInWorld(self.pc, body)
            r = np.r_[p, 0.0] - X.translation()
            return (V.translational() + np.cross(V.rotational(), r))[:2]

        link_body = self._bodies[FINGER_JOINTS[finger][link]]
        return at(self._object) - at(link_body)

    # ---------------------------------------------------------------- running
    def run(self, t_grid, control=None, stops=()) -> dict:
        """Step to the end of ``t_grid`` (s), recording at its times: the state and
        the contacts at each sample, and per sample the share of Drake's steps since
        the previous one at which each finger carried no force (``no_force_steps``,
        read every :data:`READOUT_STRIDE`-th step).

        ``control``: the closed loop's ``control(plant)``, called at each of the times
        ``stops`` (s, ascending) and setting τ (:meth:`set_torque`), held until it is
        set again; None runs the open-loop τ(t) the plant was built with.  At a stop
        the plant has advanced to half a step before it: its state is the one of the
        step at that time, and a τ set there acts from that step on (a stop exactly on
        a step's time would fall before or after the step by a rounding).

        Raises:
            PlantError: a non-finite state, with the time it appeared and the record
                up to then.
        """
        pd = _pydrake()
        t_grid = np.asarray(t_grid, dtype=float)
        dt = self.settings.timestep
        rec = {"t": [], "state": [], "contacts": [], "no_force_steps": [], "tau": []}
        port = self.plant.get_actuation_input_port()
        counts = {"steps": 0, "none": np.zeros(2)}
        j = [0]

        def monitor(context):
            t = context.get_time()
            n = round(t / dt)
            # A step's end (not a stop between), every READOUT_STRIDE-th one.
            if abs(t / dt - n) < 0.25 and n % READOUT_STRIDE == 0:
                counts["steps"] += 1
                counts["none"] += self.forces_now() <= self.thresholds.min_normal_force
            while j[0] < len(t_grid) and t >= t_grid[j[0]] - 0.25 * dt:
                st = self.state()
                if not (np.all(np.isfinite(st.theta)) and np.all(np.isfinite(st.c))):
                    raise PlantError(f"Drake's state is not finite at t = {t:.6g} s", t)
                rec["t"].append(t_grid[j[0]])
                rec["state"].append(st)
                rec["contacts"].append(self.contacts())
                rec["tau"].append(port.Eval(self.pc).copy())  # applied from then on
                rec["no_force_steps"].append(counts["none"] / max(counts["steps"], 1))
                counts["steps"], counts["none"] = 0, np.zeros(2)
                j[0] += 1
            return pd.EventStatus.Succeeded()

        self.simulator.set_monitor(monitor)
        self.simulator.Initialize()
        end = float(t_grid[-1])
        for t in stops if control is not None else ():
            if t >= end - 0.5 * dt:
                break
            if t - 0.5 * dt > self.context.get_time():
                self.simulator.AdvanceTo(float(t) - 0.5 * dt)
            control(self)
        self.simulator.AdvanceTo(end)
        return rec
