"""A sensor lever-arm error: one IMU's position is not the vessel file's.

Vessel file: ``points.<point>`` (moved by the offset, body frame).  Fit: linear least squares, from the
data alone where other IMUs are in the trials, else against the twin.
"""

from __future__ import annotations

import math

import numpy as np

from vtwin.diagnosis.effect import Concealment, Effect, EffectError, Parameter
from vtwin.diagnosis.workspace import Fit, Hypothesis, trial_jackknife_std


def _move_point(doc, p):
    pts = doc.get("points") or {}
    name = p["point"]
    if name not in pts:
        raise EffectError(f"sensor_lever_arm: point {name!r} is not in the vessel file (points: {', '.join(pts)})")
    pts[name] = [round(float(a) + float(b), 6) for a, b in zip(pts[name], p["offset_m"])]
    return doc


def _facts(twin, truth, truth_ds, p, decay_heels_deg) -> dict:
    n = p["point"]
    return {"point": {"name": n, "file_position_m": twin.vessel.points[n].tolist(),
                      "true_position_m": truth.vessel.points[n].tolist(),
                      "distance_m": float(np.linalg.norm(truth.vessel.points[n] - twin.vessel.points[n]))}}


def _evidence(lr, fit) -> list:
    if fit is None:
        return []
    sig = [m for m in lr.mismatches if m.significant]
    pt = fit.params.get("point")
    own = [m for m in sig if m.channel.startswith(f"{pt}/acc_") and m.metric in ("nrmse", "gain_ratio")]
    gyro = [m for m in sig if m.channel.startswith(f"{pt}/gyro_")]
    return [f"{len(own)} significant acceleration mismatches at {pt}, {len(gyro)} on its rates"]


class SensorLeverArm(Hypothesis):
    """One IMU's position.  With other IMUs in the trials, from the data alone
    (:func:`vtwin.signals.imu_geometry.relative_position_rows`: the specific-force difference to every other IMU is
    the relative acceleration of the positions, from the gyros), so that the twin's own motion errors do not
    leak in; with one IMU only, against the twin: the specific force is affine in the position,
    f_rec - f_twin(r) = A(t) dr, A's columns from the twin at r + e_k.  Linear least squares either way."""

    effect = "sensor_lever_arm"
    recipe = staticmethod(_move_point)

    def __init__(self, ws, base, point):
        super().__init__(ws, base)
        self.point = point

    def channels(self, c):
        return c.startswith(self.point + "/acc_")

    def _data_rows(self, names):
        from vtwin.signals.imu_geometry import relative_position_rows

        rows, rhs, groups = [], [], []
        for i_trial, n in enumerate(names):
            got = relative_position_rows(self.ws.trials[n], self.point, self.base.model.vessel.points,
                                         max_samples=self.ws.opts.max_residual_samples)
            if got is not None:
                rows.append(got[0])
                rhs.append(got[1])
                groups.append(np.full(got[1].size, i_trial))
        return rows, rhs, groups

    def _twin_rows(self, names):
        from vtwin.dynamics.timedomain import point_kinematics

        ws, v = self.ws, self.base
        r0 = np.asarray(v.model.vessel.points[self.point], float)
        rows, rhs, groups = [], [], []
        for i_trial, n in enumerate(names):
            run = ws.run(v, n)
            for ax in range(3):
                c = f"{self.point}/acc_{'xyz'[ax]}"
                ch = ws.chan[n].get(c)
                if ch is None or not ch["informative"]:
                    continue
                step = max(1, ch["t"].size // ws.opts.max_residual_samples)
                tt = ch["t"][::step]
                base_f = run.channel(c, tt)
                cols = []
                for k in range(3):
                    e = np.zeros(3)
                    e[k] = 1.0
                    kin = point_kinematics(v.model, r0 + e, run.sim_x, run.sim_v, run.sim_a)
                    cols.append(np.interp(tt, run.sim_t_s, kin["specific_force"][:, ax]) - base_f)
                A = np.column_stack(cols)
                A -= A.mean(axis=0)
                y = ch["y"][::step] - (base_f - base_f.mean())
                rows.append(A / ch["sd"])
                rhs.append(y / ch["sd"])
                groups.append(np.full(y.size, i_trial))
        return rows, rhs, groups

    def fit(self, names):
        rows, rhs, groups = self._data_rows(names)
        source = "the specific-force differences to the other IMUs (data only)"
        if not rows:
            rows, rhs, groups = self._twin_rows(names)
            source = "the twin's specific force (no other IMU to compare with)"
        if not rows:
            return None
        A, y, groups = np.vstack(rows), np.concatenate(rhs), np.concatenate(groups)
        n_sigma = self.ws.opts.n_sigma

        def solve(cols):
            dr = np.zeros(3)
            if not cols:
                return dr, np.zeros((3, 3)), 1.0
            Ak = A[:, cols]
            sol, *_ = np.linalg.lstsq(Ak, y, rcond=None)
            dr[cols] = sol
            res = y - A @ dr
            s2 = float(res @ res) / max(y.size - len(cols), 1)
            r1 = float(np.dot(res[:-1], res[1:]) / max(float(res @ res), 1e-300))
            r1 = min(max(r1, 0.0), 0.999)
            cov = np.zeros((3, 3))
            cov[np.ix_(cols, cols)] = s2 * np.linalg.inv(Ak.T @ Ak) * (1 + r1) / (1 - r1)
            # no smaller than the spread of the leave-one-trial-out estimates (residual y - A dr: J = -A)
            jk = trial_jackknife_std(-Ak, res, groups)
            for j, k in enumerate(cols):
                if math.isfinite(jk[j]) and jk[j] ** 2 > cov[k, k]:
                    scale = jk[j] / math.sqrt(cov[k, k]) if cov[k, k] > 0 else 1.0
                    cov[k, :] *= scale
                    cov[:, k] *= scale
            return dr, cov, r1
        try:
            # an axis the motions do not excite (moving the point along it changes no reading: x in a
            # beam sea of a sway-heave-roll twin) is not resolved at all: left out before the inversion.
            # Measured rates make such a column gyro noise, not zero (x under pure roll: 2.7 % of the
            # strongest column with 1.5e-4 rad/s gyro noise at 10 Hz, tests/test_imu_geometry.py; with a
            # pitch motion 72 %): below 10 % of the strongest it is taken as unexcited
            norms = np.linalg.norm(A, axis=0)
            cols = [k for k in range(3) if norms[k] > 0.1 * max(float(norms.max()), 1e-300)]
            dr, cov, _ = solve(cols)
            sd_full = np.sqrt(np.clip(np.diag(cov), 0, None))
            sd_full[[k for k in range(3) if k not in cols]] = math.inf
            # an axis the trials do not resolve (|dr| < n_sigma sd) is left as the file has it: moving it by
            # an estimate that is mostly noise would worsen held-out data
            resolved = [k for k in cols if abs(dr[k]) >= n_sigma * sd_full[k]]
            if resolved != cols:
                cols = resolved
                dr, cov, _ = solve(cols)
        except np.linalg.LinAlgError:
            return None
        sd = np.where(np.isin(np.arange(3), cols), np.sqrt(np.clip(np.diag(cov), 0, None)), sd_full)
        z = float(np.sqrt(dr[cols] @ np.linalg.solve(cov[np.ix_(cols, cols)], dr[cols]))) if cols else 0.0
        p = {"point": self.point, "offset_m": [float(x) for x in dr], "distance_m": float(np.linalg.norm(dr)),
             "axes_fitted": ["xyz"[k] for k in cols]}
        notes = [f"from {source}",
                 f"rates of {self.point} are unaffected by its position (rigid body): they check the CoG motion"]
        unres = [("xyz"[k], float(sd_full[k])) for k in range(3) if k not in cols]
        if unres:
            notes.append("not resolved by these trials, left as the vessel file has it: "
                         + ", ".join(f"{ax} (sd {v:.2g} m)" for ax, v in unres))
        return Fit(p, {"offset_m": [float(x) for x in sd]}, self._doc({"point": self.point, "offset_m": dr.tolist()}),
                    z if math.isfinite(z) else math.nan, notes, sd_parts={"offset_m": {}})

    @property
    def label(self):
        return f"{self.effect}:{self.point}"


def _hypotheses(ws, base) -> list:
    """One per IMU of the recording that the vessel file places."""
    pts = {c.rpartition("/")[0] for ch in ws.chan.values() for c in ch if "/acc_" in c}
    return [SensorLeverArm(ws, base, p) for p in sorted(pts) if p in base.model.vessel.points]


EFFECT = Effect(
    "sensor_lever_arm", 70,
    "one sensor's position is not the vessel file's",
    "one IMU's accelerations differ while the CoG motion and the other IMUs agree, by a rigid-body "
    "lever-arm term alpha x dr + w x (w x dr); its rates agree",
    parameters=(Parameter("point", "", "the IMU (a point of the vessel file)"),
                Parameter("offset_m", "m", "true minus file position, body frame (x, y, z)")),
    recipe=_move_point,
    hypotheses=_hypotheses,
    evidence=_evidence,
    kind="sensor",
    conceal=Concealment(required=("point", "offset_m"), facts=_facts),
)
