"""One DWA control step, vectorised over every (v, ω) sample and every horizon step at once.

`DWAPlanner.step` is: window -> samples (`samples`, steps 1-3) -> filters (`apply_filters`, step 4: the
safety mechanisms of `filters`, in order; each sample's rejecting filter is recorded) -> critics (`score`,
step 5: `critics`, each with its own weight) -> choose (`choose`). With recording on, the step keeps a
`StepDiagnostics` of numpy arrays (every sample's raw and normalised score per critic, the total and the
rejecting filter).

The step, top to bottom:

1. Sample the dynamic window (`window.sample_window`): n samples (v_i, ω_i).
2. Predict each sample's trajectory at constant (v_i, ω_i) with the exact arc, at times k·dt, k = 0..M,
   as one [n, M+1] array. The first ``predict_time`` of it is the *prediction* that the critics score; with
   ``braking`` on, the admissibility check runs further, to the point where the robot, applying (v_i, ω_i)
   for one period and then braking at ``acc`` along the same arc, would stop (Fox et al.'s admissible
   velocities: arc length v·dt + v²/(2·acc)).
3. Clearance of every predicted point: the static distance field of what the robot has seen (distances to
   the cell squares' boundaries) and the discs of the moving obstacles it perceives, at their current
   positions or, with ``predict_dynamic``, at their constant-velocity predictions for that point's time.
   For the moving obstacles the robot is taken to stay where its check horizon ends (it has braked to a
   stop there) until the longest horizon, so a trajectory that stops in an oncoming obstacle's way is not
   safe; with obstacles frozen at their current positions this changes nothing. With ``dynamic_horizon``
   > 0 (default 12 s, beyond the paper: docs/dwa.md) the moving obstacles are also checked, for
   admissibility only, at their constant-velocity predictions up to that time, the robot held at its stop
   point: a robot that takes 10 s to reach full speed and cannot reverse must not drive, or stop, into the
   corridor an obstacle is about to sweep.
4. Admissibility: a sample is admissible when the clearance along its check horizon never drops below the
   safe distance. If the robot is already closer than that (a moving obstacle came to it, or an obstacle
   appeared), the bar is its current clearance: a trajectory may not get any closer, so it can escape.
   Static and moving obstacles have separate bars, so escaping a moving obstacle never licenses getting
   closer than the safe distance to a wall.
   Samples outside the window are never generated. A caller may pass a speed cap (the simulation's route
   braking: slow enough to stop at the goal and to take the next turns); faster samples are inadmissible,
   except the window's slowest speed when even that is above the cap. The order of the filters and what
   kind each is (rejection, cap, preference): `filters`.
5. Score the admissible samples with the critics, normalise each over the admissible set (`critics`), add
   with the weights; the best sample is the command. Ties go to the lowest sample index (deterministic).
   If no forward sample is admissible but a reversing one passes every other filter (the robot is backing
   up), slow the reversal down ("reverse"). Else, if a moving obstacle is in sight, evade: take the sample
   that keeps the static bar and stays farthest from the moving obstacles' constant-velocity prediction
   over the braking horizon (a robot that stops waits to be hit); with the robot preset, first the samples
   whose first conflict with that prediction over the long horizon comes latest (`conflict_time`). If
   nothing keeps the static bar, brake as hard as the window allows, keeping the curvature.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..footprint import CircleCover, Footprint, robot_footprint
from ..params import ParamError
from ..registry import register
from .checks import escape_paths, moving_mins, turn_back_min
from .config import DWAConfig, RobotLimits
from .critics import Critic, CriticInput, build_critics
from .filters import Filter, ForwardOnly, Obstacles, Samples, TurnBack, build_filters
from .window import arc, dynamic_window, sample_window
from .world import FieldClearance

#: The paper preset's body for the footprint kernel: one circle of radius 0 at the pose point.
_POINT = np.zeros((1, 2))


@dataclass
class StepDiagnostics:
    """Every sample of one step, as numpy arrays (recorded with ``DWAPlanner(record=True)`` or
    ``step(..., record=True)``). Column j of `raw` / `normalised` is critic ``critic_names[j]``; a sample's
    `rejected_by` is the index into ``filter_names`` of the first filter that rejected it, -1 when it is
    admissible (scored by the critics). `raw` is every sample's score, admissible or not; `normalised` is 0
    and `total` -inf off the admissible set (nothing admissible: normalised all 0)."""

    v: np.ndarray  # [n]
    w: np.ndarray  # [n]
    raw: np.ndarray  # [n, k]
    normalised: np.ndarray  # [n, k]
    weights: np.ndarray  # [k]
    total: np.ndarray  # [n]
    rejected_by: np.ndarray  # [n] int8
    critic_names: tuple[str, ...]
    filter_names: tuple[str, ...]
    best: int


@dataclass
class StepResult:
    """The command and everything the step evaluated (for tests, plots and the dashboard)."""

    v: float
    w: float
    best: int  # index of the chosen sample, -1 when braking
    mode: str  # "dwa" (best admissible sample), "reverse" (backing up: slow the reversal down), "evade" (no
    #            admissible sample because of a moving obstacle: the static-safe sample farthest from the
    #            moving obstacles, reversing allowed) or "brake" (nothing static-safe)
    samples_v: np.ndarray
    samples_w: np.ndarray
    xs: np.ndarray  # [n, M+1] predicted positions (metres), k = 0..M
    ys: np.ndarray
    ths: np.ndarray
    n_pred: int  # the prediction is xs[:, :n_pred + 1]
    check_len: np.ndarray  # [n] number of steps (after k = 0) in each sample's admissibility check
    clearance_check: np.ndarray  # [n] min clearance over the check horizon
    clearance_pred: np.ndarray  # [n] min clearance over the prediction (the dist critic's input)
    threshold: float  # the lower of the two admissibility bars used this step
    thr_static: float  # bar for static obstacles: min(safe distance, static clearance now)
    thr_dyn: float  # bar for moving obstacles: min(safe distance, their clearance now)
    static_check: np.ndarray  # [n] min static clearance over the check horizon
    dyn_check: np.ndarray  # [n] min moving-obstacle clearance over the check horizon and, with
    #                        dynamic_horizon, of the dynamic_horizon filter's measure (inf: none seen)
    back_check: np.ndarray  # [n] the same if every moving obstacle turned back now (inf: not checked)
    cautious: bool  # the turn-back hypothesis was met by some forward sample, so admissibility includes it
    evade_score: np.ndarray  # [n] clearance to the moving obstacles' constant-velocity prediction over the
    #                          braking horizon (what "evade" maximises)
    admissible: np.ndarray  # [n] bool: safe forward samples, the set the critics score
    normalised: dict[str, np.ndarray]  # critic -> [n] normalised scores (0 where inadmissible)
    total: np.ndarray  # [n] weighted sum (-inf where inadmissible)
    rejected_by: (
        np.ndarray
    )  # [n] index into the planner's filter_names of the first rejecting filter (-1: none)
    diagnostics: StepDiagnostics | None = None  # with recording on


class DWAPlanner:
    """A DWA local planner: its kinematic limits, its config, its filters and critics, and the step.

    `critics` (`critics.build_critics`) and `filters` (`filters.build_filters`) are built once from the
    config; `record` turns on the per-step `StepDiagnostics`."""

    def __init__(self, name: str, robot: RobotLimits, config: DWAConfig, record: bool = False):
        self.name, self.robot, self.config, self.record = name, robot, config, record
        c, r = config, robot
        self.n_pred = max(1, int(round(c.predict_time / c.dt)))
        horizon = c.predict_time
        if c.braking:
            horizon = max(horizon, c.dt + r.v_max / (2.0 * r.acc))
        self.n_steps = max(self.n_pred, int(math.ceil(horizon / c.dt - 1e-9)))
        self.times = np.arange(self.n_steps + 1) * c.dt  # [M+1]
        # moving obstacles are checked until the longer of the check horizon and dynamic_horizon (the robot
        # holding its stop point after its check horizon ends)
        self.n_dyn = max(self.n_steps, int(math.ceil(c.dynamic_horizon / c.dt - 1e-9)))
        self.times_dyn = np.arange(self.n_dyn + 1) * c.dt  # [D+1]
        self.critics: tuple[Critic, ...] = build_critics(c, r, self.n_pred)
        self.filters: tuple[Filter, ...] = build_filters(c)
        self.critic_names = tuple(cr.name for cr in self.critics)
        self.filter_names = tuple(f.name for f in self.filters)
        # the preset (docs/dwa.md, "Presets"): the body whose clearance the filters and the dist critic test
        self.margin = c.margin  # the admissibility bar, metres
        self.footprint: Footprint | None = None
        self.cover: CircleCover | None = None
        self.reach = 0.0  # metres added to every moving obstacle's radius (the body's circumscribed radius)
        if c.preset == "robot":
            self.footprint = robot_footprint()
            self.cover = self.footprint.circle_cover()
            self.reach = self.footprint.circumscribed_radius
        self._forward_index = self.filter_names.index(ForwardOnly.name)
        # where the turn-back preference sits (the forward filter when it is switched off)
        names = self.filter_names
        self._turn_back_index = names.index(TurnBack.name) if TurnBack.name in names else self._forward_index

    def static_clearance(
        self,
        obs: Obstacles,
        xs: np.ndarray,
        ys: np.ndarray,
        ths: np.ndarray,
        upto: np.ndarray | None = None,
        bar: float = -np.inf,
        prune: bool = False,
    ) -> np.ndarray:
        """Clearance (metres) of the body at poses (xs, ys, ths) from the seen static obstacles: of the centre
        (paper preset), or of the footprint's circle cover less the field's interpolation bound (robot).
        With `upto` [n] (poses [n, K]): only the poses k <= upto[i] of row i; the others are inf. With a
        `bar`, a row may stop at its first value below it, the rest of the row -inf (for ``.min(axis=1) >=
        bar``). A `FieldClearance` is looked up in one kernel (bit-identical to its numpy lookup); with
        `prune` (FieldClearance only) a value may exceed the exact one where it does not lower its row's
        running minimum: each row's prefix minima and first value stay exact."""
        fc, cover = obs.static, self.cover
        if isinstance(fc, FieldClearance):
            if cover is None:  # one circle of radius 0 at the pose point: the field at the point itself
                return fc.cover_clearance(_POINT, 0.0, xs, ys, 0.0, upto, bar, prune=prune)
            err = obs.static_error
            return fc.cover_clearance(cover.offsets, cover.radius, xs, ys, ths, upto, bar, err, prune) - err
        if cover is None:
            out = obs.static(xs, ys)
        else:
            out = cover.clearance(obs.static, xs, ys, ths) - obs.static_error
        if upto is None:
            return out
        return np.where(np.arange(np.shape(out)[1])[None, :] <= np.asarray(upto)[:, None], out, np.inf)

    def body_obstacles(self, obs: Obstacles) -> Obstacles:
        """`obs` with each moving disc grown by the body's circumscribed radius (robot preset), so that every
        moving-obstacle clearance below is measured from the body's outline, whatever its heading."""
        if self.reach == 0.0 or not len(obs.radii):
            return obs
        return replace(obs, radii=obs.radii + self.reach)

    def conflict_time(self, s: Samples) -> np.ndarray:
        """[n] robot preset's evade: the first time (s) at which the body would come closer than the moving bar
        (``thr_dyn``) to a moving obstacle's constant-velocity prediction, the robot held at its stop point
        after its check horizon; inf if not within dynamic_horizon. (Only when no sample is admissible: a few
        [obstacles, samples, steps] arrays.)"""
        obs = s.obs
        tau = self.times_dyn[: self.n_dyn + 1]
        hold = np.minimum(s.n_check, s.xs.shape[1] - 1)
        h = np.minimum(np.arange(len(tau))[None, :], hold[:, None])  # [n, D + 1]
        rx, ry = np.take_along_axis(s.xs, h, 1), np.take_along_axis(s.ys, h, 1)
        ox = obs.positions[:, 0, None, None] + obs.velocities[:, 0, None, None] * tau[None, None, :]
        oy = obs.positions[:, 1, None, None] + obs.velocities[:, 1, None, None] * tau[None, None, :]
        d = np.hypot(rx[None] - ox, ry[None] - oy) - obs.radii[:, None, None]  # [o, n, D + 1]
        bad = (d < s.thr_dyn - 1e-12).any(axis=0)
        return np.where(bad.any(axis=1), tau[bad.argmax(axis=1)], np.inf)

    def escape_clearance(self, s: Samples, floor: np.ndarray | None = None) -> np.ndarray:
        """[n] the best clearance to the moving obstacles' constant-velocity prediction over dynamic_horizon of
        two escape manoeuvres: the sample for one period, then speeding up at `acc` to v_max keeping ω (along
        its arc) or with ω = 0 (straight on). A manoeuvre that comes closer than the static bar to a seen
        static obstacle is no escape (-inf). Reversing samples have no escape manoeuvre (-inf). With `floor`
        [n], a manoeuvre no farther than floor[i] is not checked against the static obstacles (it cannot
        raise ``max(floor, escape)``, which stays exact; the escape alone may then be lower)."""
        c, r = self.config, self.robot
        xs, ys, ths, V, W, obs = s.xs, s.ys, s.ths, s.V, s.W, s.obs
        D = self.n_dyn
        j = np.arange(1, D)  # steps after the first period
        speed = np.minimum(np.maximum(V, 0.0)[:, None] + r.acc * c.dt * j[None, :], r.v_max)  # [n, D-1]
        best = np.full(V.shape, -np.inf)
        low = np.full(V.shape, -np.inf) if floor is None else floor
        bar = s.thr_static - 1e-12
        forward = V >= 0.0  # reversing samples have no escape
        if not forward.any():
            return best
        for w_go in (W, np.zeros_like(W)):
            px, py, d = escape_paths(
                xs, ys, ths[:, 1], w_go, c.dt, speed, forward, obs.positions, obs.velocities, obs.radii,
                self.times_dyn,
            )  # fmt: skip
            need = forward & (d > best) & (d > low)  # only these can change the result
            if not need.any():
                continue
            upto = np.where(need, D, -1)
            if self.cover is None:
                ok = self.static_clearance(obs, px, py, 0.0, upto, bar, prune=True).min(axis=1) >= bar
            else:
                pth = np.concatenate([ths[:, :2], ths[:, 1, None] + w_go[:, None] * j[None, :] * c.dt], 1)
                ok = self.static_clearance(obs, px, py, pth, upto, bar, prune=True).min(axis=1) >= bar
            best = np.maximum(best, np.where(ok & need, d, -np.inf))
        return best

    def turn_back_clearance(self, s: Samples) -> np.ndarray:
        """[n] clearance to every moving obstacle turned back now (velocity reversed), the robot held at its
        stop point after its check horizon, until it could have stopped and backed away at that obstacle's
        speed (without reversing: until dynamic_horizon); inf with no obstacle in sight."""
        c, r, obs = self.config, self.robot, s.obs
        if s.long_check is None:
            return np.full(s.V.shape, np.inf)
        speed = np.hypot(obs.velocities[:, 0], obs.velocities[:, 1])
        if r.v_reverse > 0.0:
            extra = np.ceil(np.minimum(speed, r.v_reverse) / (r.acc * c.dt) - 1e-9).astype(int)
            until = np.minimum(s.n_check[None, :] + extra[:, None], self.n_dyn)  # [o, n]
        else:
            until = np.full((len(speed), len(s.V)), self.n_dyn)
        return turn_back_min(
            s.xs, s.ys, s.n_check, obs.positions, obs.velocities, obs.radii, self.times_dyn, until
        )

    def approach_cap(self, pose: tuple[float, float, float], obs: Obstacles) -> float:
        """The highest speed from which the robot could brake to a stop the safe distance short of every
        moving obstacle ahead of it, each coming at its closing speed u: v = −u + sqrt(u² + 2·acc·margin),
        the root of v²/(2·acc) + u·v/acc = margin (inf when no obstacle is ahead)."""
        x0, y0, th0 = pose
        rel = obs.positions - np.array([x0, y0])
        dist = np.maximum(np.hypot(rel[:, 0], rel[:, 1]), 1e-12)
        ahead = rel[:, 0] * math.cos(th0) + rel[:, 1] * math.sin(th0) > 0.0
        if not ahead.any():
            return math.inf
        closing = np.maximum(-(obs.velocities * rel).sum(axis=1) / dist, 0.0)
        margin = np.maximum(dist - obs.radii - self.margin, 0.0)
        cap = -closing + np.sqrt(closing**2 + 2.0 * self.robot.acc * margin)
        return float(cap[ahead].min())

    def check_steps(self, v: np.ndarray) -> np.ndarray:
        """Per sample: how many prediction steps (after k = 0) the admissibility check covers."""
        c, r = self.config, self.robot
        if not c.braking:
            return np.full(v.shape, self.n_pred)
        t_stop = c.dt + np.abs(v) / (2.0 * r.acc)  # time at constant v to cover |v|·dt + v²/(2a)
        return np.clip(
            np.ceil(np.maximum(c.predict_time, t_stop) / c.dt - 1e-9).astype(int), self.n_pred, self.n_steps
        )

    # ------------------------------------------------------------------------------ the step
    def samples(
        self,
        pose: tuple[float, float, float],
        vel: tuple[float, float],
        obs: Obstacles,
        speed_cap: float | None = None,
    ) -> Samples:
        """Steps 1-3 of the module docstring: the window's samples, their arcs and their clearances."""
        c, r = self.config, self.robot
        x0, y0, th0 = pose
        obs = self.body_obstacles(obs)
        # the reversing window only when a moving obstacle is in sight (or the robot is already backing up)
        reverse = r.v_reverse > 0.0 and (len(obs.radii) > 0 or vel[0] < 0.0)
        V, W = sample_window(vel[0], vel[1], r, c.dt, reverse)
        xs, ys, ths = arc(x0, y0, th0, V[:, None], W[:, None], self.times[None, :])  # [n, M+1]
        n_check = self.check_steps(V)
        # inf beyond the check horizon; pruned: only its prefix minima (the check, the prediction) and static[0, 0]
        # (the robot's pose) are used, and they are exact
        static = self.static_clearance(obs, xs, ys, ths, upto=n_check, prune=True)
        thr_static = min(self.margin, float(static[0, 0]))  # k = 0 is the robot's position
        dyn = np.full(static.shape, np.inf)
        dyn_short = np.full(V.shape, np.inf)
        long_check = None
        evade_score = np.full(V.shape, np.inf)
        if len(obs.radii):
            # (one kernel pass each, `checks.moving_mins`: the minima over obstacles and steps)
            p, u, rad, M = obs.positions, obs.velocities, obs.radii, self.n_steps
            zeros = np.zeros_like(self.times)
            # the critics see the moving obstacles at their current positions (the paper) or, with
            # predict_dynamic, at their constant-velocity predictions (`dyn`); the constant-velocity
            # prediction, the robot held at its stop point after its check horizon: its minimum over the
            # braking horizon (what "evade" maximises) and over the long horizon. With predict_dynamic the
            # first M + 1 steps of that prediction are `dyn` itself (times[k] == times_dyn[k]): one pass.
            n_long = self.n_dyn if c.dynamic_horizon > 0.0 else M
            long_tau = self.times_dyn[: n_long + 1]
            if c.predict_dynamic:
                dyn, mins = moving_mins(xs, ys, n_check, p, u, rad, long_tau, M, (M, n_long))
                evade_score, long_check = mins[0], mins[1]
                # admissibility keeps the paper's check too: an obstacle may also stop where it is
                frozen = moving_mins(xs, ys, n_check, p, u, rad, zeros, -1, (M,))[1][0]
                dyn_short = np.minimum(evade_score, frozen)  # evade_score is dyn.min(axis=1) here
            else:
                dyn, mins = moving_mins(xs, ys, n_check, p, u, rad, zeros, M, (M,))
                dyn_short = mins[0]  # dyn.min(axis=1)
                _, mins = moving_mins(xs, ys, n_check, p, u, rad, long_tau, -1, (M, n_long))
                evade_score, long_check = mins[0], mins[1]
        return Samples(
            pose=pose,
            obs=obs,
            V=V,
            W=W,
            forward=r.v_min <= V,
            xs=xs,
            ys=ys,
            ths=ths,
            n_check=n_check,
            static=static,
            static_check=static.min(axis=1),
            dyn=dyn,
            dyn_short=dyn_short,
            long_check=long_check,
            evade_score=evade_score,
            thr_static=thr_static,
            thr_dyn=min(self.margin, float(dyn[0, 0])),  # dyn[:, 0]: the obstacles where they are now
            speed_cap=speed_cap,
        )

    def apply_filters(self, s: Samples) -> np.ndarray:
        """[n] int8: the index of the first filter that rejects each sample, -1 when every filter keeps it."""
        rejected_by = np.full(s.V.shape, -1, dtype=np.int8)
        alive = np.ones(s.V.shape, dtype=bool)
        for i, f in enumerate(self.filters):
            keep = f.keep(self, s, alive)
            if keep is None:
                continue
            rejected_by[alive & ~keep] = i
            alive &= keep
        return rejected_by

    def critic_input(
        self, s: Samples, target: tuple[float, float], start: tuple[float, float]
    ) -> CriticInput:
        clear = np.minimum(s.static, s.dyn)
        return CriticInput(
            v=s.V,
            w=s.W,
            end_x=s.xs[:, self.n_pred],
            end_y=s.ys[:, self.n_pred],
            end_th=s.ths[:, self.n_pred],
            clearance=clear[:, : self.n_pred + 1].min(axis=1),
            cur=(s.pose[0], s.pose[1]),
            start=start,
            target=target,
        )

    def score(
        self, ci: CriticInput, admissible: np.ndarray
    ) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray]:
        """Step 5: each critic's raw and normalised scores and the weighted total (-inf off `admissible`)."""
        raws, norms = [], []
        acc = np.zeros(ci.v.shape)
        for cr in self.critics:
            raw = cr.score(ci)
            norm = cr.normalise(raw, admissible)
            raws.append(raw)
            norms.append(norm)
            acc += cr.weight * norm
        return raws, norms, np.where(admissible, acc, -np.inf)

    def step(
        self,
        pose: tuple[float, float, float],
        vel: tuple[float, float],
        obs: Obstacles,
        target: tuple[float, float],
        start: tuple[float, float],
        speed_cap: float | None = None,
        record: bool | None = None,
    ) -> StepResult:
        """One control step from `pose` (x, y, θ in metres/radians) and current `vel` (v, ω), toward
        `target`; `start` is the episode's start point (Eq. 6); `speed_cap` in m/s (see the docstring);
        `record` (default: the planner's) keeps the step's `StepDiagnostics`."""
        record = self.record if record is None else record
        s = self.samples(pose, vel, obs, speed_cap)
        rejected_by = self.apply_filters(s)
        ci = self.critic_input(s, target, start)
        scored = self.score(ci, rejected_by == -1) if (rejected_by == -1).any() or record else None
        total = scored[2] if scored is not None else np.full(s.V.shape, -np.inf)
        choice = self.choose(s, vel, rejected_by, total)
        return self._result(s, ci, rejected_by, scored, total, choice, record)

    def _result(
        self,
        s: Samples,
        ci: CriticInput,
        rejected_by: np.ndarray,
        scored: tuple[list[np.ndarray], list[np.ndarray], np.ndarray] | None,
        total: np.ndarray,
        choice: tuple[int, str, float, float],
        record: bool,
    ) -> StepResult:
        best, mode, v_cmd, w_cmd = choice
        admissible = rejected_by == -1
        raws, norms = (scored[0], scored[1]) if scored is not None else ([], [])
        back_check = s.measures.get(TurnBack.name, np.full(s.V.shape, np.inf))
        # the turn-back hypothesis counts when a forward sample that passed the filters before it meets it
        before = (rejected_by == -1) | (rejected_by >= self._turn_back_index)
        met = before & (back_check >= s.thr_dyn - 1e-12) & s.forward
        diag = None
        if record:
            empty = np.zeros((len(s.V), 0))
            diag = StepDiagnostics(
                v=s.V,
                w=s.W,
                raw=np.stack(raws, axis=1) if raws else empty,
                normalised=np.stack(norms, axis=1) if norms else empty,
                weights=np.array([cr.weight for cr in self.critics]),
                total=total,
                rejected_by=rejected_by,
                critic_names=self.critic_names,
                filter_names=self.filter_names,
                best=best,
            )
        dyn_check = s.dyn_check()
        return StepResult(
            v=v_cmd,
            w=w_cmd,
            best=best,
            mode=mode,
            samples_v=s.V,
            samples_w=s.W,
            xs=s.xs,
            ys=s.ys,
            ths=s.ths,
            n_pred=self.n_pred,
            check_len=s.n_check,
            clearance_check=np.minimum(s.static_check, dyn_check),
            clearance_pred=ci.clearance,
            threshold=min(s.thr_static, s.thr_dyn),
            thr_static=s.thr_static,
            thr_dyn=s.thr_dyn,
            static_check=s.static_check,
            dyn_check=dyn_check,
            back_check=back_check,
            cautious=bool(met.any()),
            evade_score=s.evade_score,
            admissible=admissible,
            normalised=dict(zip(self.critic_names, norms)) if admissible.any() else {},
            total=total,
            rejected_by=rejected_by,
            diagnostics=diag,
        )

    def choose(
        self, s: Samples, vel: tuple[float, float], rejected_by: np.ndarray, total: np.ndarray
    ) -> tuple[int, str, float, float]:
        """Step 5's choice: (sample index or -1, mode, v, ω). Ties go to the lowest index."""
        V, W = s.V, s.W
        if (rejected_by == -1).any():
            best = int(np.argmax(total))
            return best, "dwa", float(V[best]), float(W[best])
        cand = rejected_by == self._forward_index  # safe reversing samples: passed every filter but `forward`
        if cand.any():
            # backing up, and a reversing sample is safe: slow the reversal down (the highest v), farthest
            # from the moving obstacles among those; forward samples come back once v reaches 0
            top = cand & (float(V[cand].max()) - 1e-12 <= V)
            best = int(np.argmax(np.where(top, s.dyn_check(), -np.inf)))
            return best, "reverse", float(V[best]), float(W[best])
        static_ok = s.static_check >= s.thr_static - 1e-12
        if len(s.obs.radii) and self.footprint is not None and s.long_check is not None and static_ok.any():
            # robot preset: evade by the latest first conflict with the moving obstacles over the long
            # horizon (`conflict_time`; inf: none), then by the clearance over the braking horizon. Struck
            # whatever it does, the clearance only ranks the samples by the depth of the overlap: a robot
            # standing at a worker's lane stood still until he walked into it (docs/dwa.md, "Why the yard
            # episodes fail")
            late = np.where(static_ok, self.conflict_time(s), -np.inf)
            top = static_ok & (late >= late.max())
            best = int(np.argmax(np.where(top, s.evade_score, -np.inf)))
            return best, "evade", float(V[best]), float(W[best])
        if len(s.obs.radii) and static_ok.any():
            # a moving obstacle leaves no admissible sample: evade it (the largest clearance from the
            # moving obstacles' constant-velocity prediction over the braking horizon; reversing samples
            # included) without breaking the static bar; stopping would wait for it
            best = int(np.argmax(np.where(static_ok, s.evade_score, -np.inf)))
            return best, "evade", float(V[best]), float(W[best])
        v_cmd, w_cmd = self.brake(vel)
        return -1, "brake", v_cmd, w_cmd

    def brake(self, vel: tuple[float, float]) -> tuple[float, float]:
        """The strongest braking the window allows, keeping the curvature ω/v where it can."""
        v, w = vel
        v_lo, v_hi, w_lo, w_hi = dynamic_window(v, w, self.robot, self.config.dt)
        v_new = v_lo if v >= 0.0 else min(v_hi, 0.0)  # toward 0 from either side
        w_new = w * (v_new / v) if abs(v) > 1e-12 else 0.0
        return v_new, float(min(max(w_new, w_lo), w_hi))


# ----------------------------------------------------------------------------------------- registry
@dataclass(frozen=True)
class LocalPlannerInfo:
    name: str
    critics: str
    summary: str


LOCAL_PLANNERS: dict[str, LocalPlannerInfo] = {
    info.name: info
    for info in (
        LocalPlannerInfo(
            "dwa", "heading,dist,velocity", "traditional DWA: Eq. 4 with the normalisation of Eq. 5"
        ),
        LocalPlannerInfo(
            "improved-dwa",
            "heading,dist,velocity,DIST",
            "the paper's improved DWA: Eq. 7, adding the path-length progress DIST of Eq. 6",
        ),
    )
}


REGISTERS_PLANNERS = True  # planners.registry: the DWA variants are its kind="local" planners


def _register_local(info: LocalPlannerInfo) -> None:
    @register(info.name, DWAConfig, info.summary, kind="local", defaults={"critics": info.critics})
    def factory(config: DWAConfig) -> DWAPlanner:
        return DWAPlanner(info.name, RobotLimits(), config)


for _info in LOCAL_PLANNERS.values():
    _register_local(_info)


def local_planner_names() -> list[str]:
    return list(LOCAL_PLANNERS)


def default_config(name: str) -> DWAConfig:
    """The DWAConfig a local planner starts from (its critics set; everything else the shared defaults)."""
    if name not in LOCAL_PLANNERS:
        raise ParamError("local", f"unknown local planner {name!r}; known: {', '.join(LOCAL_PLANNERS)}")
    return DWAConfig(critics=LOCAL_PLANNERS[name].critics)


def make_local_planner(
    name: str, robot: RobotLimits | None = None, config: DWAConfig | None = None
) -> DWAPlanner:
    cfg = config if config is not None else default_config(name)
    return DWAPlanner(name, robot or RobotLimits(), cfg)
