"""Test oracle: the same DWA step as `planners.dwa.planner.DWAPlanner.step`, written the plain way: Python
loops over the samples and the horizon steps, scalar maths only (it was planners/dwa/naive.py).

An independent cross-check in the tests (both must choose the same command, and `naive_scores` recomputes a
recorded step's raw and normalised critic scores), and the reference ``trenchnav bench dwa`` times the
vectorised step against when it runs from a checkout. It reads the lattice of the same
`BoundaryDistanceField` but interpolates it itself, and maps the critics to their weights itself.
"""

from __future__ import annotations

import math

from planners.dwa.planner import DWAPlanner, Obstacles
from planners.dwa.window import sample_window
from planners.dwa.world import BoundaryDistanceField

#: the paper's weight of each critic (Eqs. 4 and 7), written out here independently of planners.dwa.critics
WEIGHT_KEYS = {"heading": "alpha", "dist": "beta", "velocity": "gamma", "DIST": "delta"}


def _field_at(f: BoundaryDistanceField, x: float, y: float) -> float:
    L = f.lattice
    ny, nx = L.shape
    u = min(max((x - f.x0) * f.k, 0.0), nx - 1.000001)
    v = min(max((y - f.y0) * f.k, 0.0), ny - 1.000001)
    i, j = int(u), int(v)
    fu, fv = u - i, v - j
    a = L[j, i] * (1 - fu) + L[j, i + 1] * fu
    b = L[j + 1, i] * (1 - fu) + L[j + 1, i + 1] * fu
    return float(a * (1 - fv) + b * fv)


def naive_step(*args, **kwargs) -> tuple[float, float, int]:
    """(v, ω, index of the chosen sample or -1): see `naive_scores` for the arguments."""
    d = naive_scores(*args, **kwargs)
    return d["v"], d["w"], d["best"]


def naive_scores(
    planner: DWAPlanner,
    field: BoundaryDistanceField,
    resolution: float,
    pose: tuple[float, float, float],
    vel: tuple[float, float],
    obs: Obstacles,
    target: tuple[float, float],
    start: tuple[float, float],
    speed_cap: float | None = None,
) -> dict:
    """The step, plain: a dict with the command ``v``, ``w``, ``best`` (the chosen sample or -1) and, per
    sample, ``V``, ``W``, ``admissible`` and, when some sample is admissible, ``raw`` and ``normalised``
    (critic name -> list over all samples; normalised 0 off the admissible set) and ``total``. `field` is in
    grid units; everything else in metres."""
    c, r = planner.config, planner.robot
    x0, y0, th0 = pose
    reverse = r.v_reverse > 0.0 and (len(obs.radii) > 0 or vel[0] < 0.0)
    V, W = sample_window(vel[0], vel[1], r, c.dt, reverse)
    n = len(V)
    fwd = [float(V[s]) >= r.v_min for s in range(n)]
    n_pred = planner.n_pred
    check = planner.check_steps(V)
    ends, clear_pred, static_check, dyn_check, back_check, evade = [], [], [], [], [], []
    static_now = dyn_now = None
    for s in range(n):
        v, w = float(V[s]), float(W[s])
        cp = cs = cd = cb = math.inf
        end = (x0, y0, th0)
        for k in range(planner.n_steps + 1):
            t = k * c.dt
            if abs(w) > 1e-12:
                x = x0 + v / w * (math.sin(th0 + w * t) - math.sin(th0))
                y = y0 - v / w * (math.cos(th0 + w * t) - math.cos(th0))
            else:
                x = x0 + v * t * math.cos(th0)
                y = y0 + v * t * math.sin(th0)
            ds = _field_at(field, x / resolution, y / resolution) * resolution
            if k <= check[s]:
                hx, hy = x, y  # after its check horizon the robot stays where it stopped
            dd = df = math.inf  # df: the obstacles where they are now (also checked with predict_dynamic)
            for o in range(len(obs.radii)):
                tau = t if c.predict_dynamic else 0.0
                ox = obs.positions[o, 0] + obs.velocities[o, 0] * tau
                oy = obs.positions[o, 1] + obs.velocities[o, 1] * tau
                dd = min(dd, math.hypot(hx - ox, hy - oy) - obs.radii[o])
                df = min(df, math.hypot(hx - obs.positions[o, 0], hy - obs.positions[o, 1]) - obs.radii[o])
            if k == 0 and static_now is None:
                static_now, dyn_now = ds, dd
            if k <= n_pred:
                cp = min(cp, ds, dd)
            if k <= check[s]:
                cs = min(cs, ds)
            cd = min(cd, dd, df)
            if k == n_pred:
                end = (x, y, th0 + w * t)
        # the constant-velocity prediction, the robot on its arc until its check horizon and held at its stop
        # point after it: over the braking horizon for evasion, up to n_dyn steps for the dynamic_horizon
        # check, and the turn-back hypothesis until the robot could have backed away at the obstacle's speed
        ev = cd_long = math.inf
        cd_short = cd
        n_long = planner.n_dyn if c.dynamic_horizon > 0.0 else planner.n_steps
        for k in range(n_long + 1):
            t = k * c.dt
            tk = min(k, int(check[s])) * c.dt
            if abs(w) > 1e-12:
                px = x0 + v / w * (math.sin(th0 + w * tk) - math.sin(th0))
                py = y0 - v / w * (math.cos(th0 + w * tk) - math.cos(th0))
            else:
                px, py = x0 + v * tk * math.cos(th0), y0 + v * tk * math.sin(th0)
            for o in range(len(obs.radii)):
                ox = obs.positions[o, 0] + obs.velocities[o, 0] * t
                oy = obs.positions[o, 1] + obs.velocities[o, 1] * t
                d = math.hypot(px - ox, py - oy) - obs.radii[o]
                if k <= planner.n_steps:
                    ev = min(ev, d)
                if c.dynamic_horizon > 0.0:
                    cd_long = min(cd_long, d)
                    if c.dynamic_reversal:
                        u = math.hypot(obs.velocities[o, 0], obs.velocities[o, 1])
                        until = planner.n_dyn
                        if r.v_reverse > 0.0:
                            extra = math.ceil(min(u, r.v_reverse) / (r.acc * c.dt) - 1e-9)
                            until = min(int(check[s]) + extra, planner.n_dyn)
                        if k <= until:
                            bx = obs.positions[o, 0] - obs.velocities[o, 0] * t
                            by = obs.positions[o, 1] - obs.velocities[o, 1] * t
                            cb = min(cb, math.hypot(px - bx, py - by) - obs.radii[o])
        # the escape manoeuvres (dynamic_escape): one period of the sample, then speeding up to v_max along
        # its arc or straight on; an escape must keep the static bar; the better one counts
        if c.dynamic_horizon > 0.0 and c.dynamic_escape and len(obs.radii) and v >= 0.0:
            bar = min(c.safe_distance, _field_at(field, x0 / resolution, y0 / resolution) * resolution)
            # the pose after the first period (exact arc)
            if abs(w) > 1e-12:
                x1 = x0 + v / w * (math.sin(th0 + w * c.dt) - math.sin(th0))
                y1 = y0 - v / w * (math.cos(th0 + w * c.dt) - math.cos(th0))
            else:
                x1, y1 = x0 + v * c.dt * math.cos(th0), y0 + v * c.dt * math.sin(th0)
            th1 = th0 + w * c.dt
            esc = -math.inf
            for w_go in (w, 0.0):
                px, py, ok, de = x1, y1, True, math.inf
                for k in range(planner.n_dyn + 1):
                    if k == 0:
                        qx, qy = x0, y0
                    elif k == 1:
                        qx, qy = x1, y1
                    else:
                        jj = k - 1
                        sp = min(v + r.acc * c.dt * jj, r.v_max)
                        th_m = th1 + w_go * (jj - 0.5) * c.dt
                        px, py = px + sp * c.dt * math.cos(th_m), py + sp * c.dt * math.sin(th_m)
                        qx, qy = px, py
                    if _field_at(field, qx / resolution, qy / resolution) * resolution < bar - 1e-12:
                        ok = False
                    t = k * c.dt
                    for o in range(len(obs.radii)):
                        ox = obs.positions[o, 0] + obs.velocities[o, 0] * t
                        oy = obs.positions[o, 1] + obs.velocities[o, 1] * t
                        de = min(de, math.hypot(qx - ox, qy - oy) - obs.radii[o])
                if ok:
                    esc = max(esc, de)
            cd = min(cd_short, max(cd_long, esc))
        else:
            cd = min(cd_short, cd_long)
        evade.append(ev)
        ends.append(end)
        back_check.append(cb)
        clear_pred.append(cp)
        static_check.append(cs)
        dyn_check.append(cd)
    thr_s = min(c.safe_distance, static_now)
    thr_d = min(c.safe_distance, dyn_now)
    safe = [static_check[s] >= thr_s - 1e-12 and dyn_check[s] >= thr_d - 1e-12 for s in range(n)]
    if speed_cap is not None:
        v_lim = max(speed_cap, min((float(V[s]) for s in range(n) if fwd[s]), default=0.0))
        safe = [safe[s] and float(V[s]) <= v_lim + 1e-12 for s in range(n)]
    if c.approach_braking and len(obs.radii):
        # the speed from which the robot could stop the safe distance short of each obstacle ahead
        cap_near = math.inf
        for o in range(len(obs.radii)):
            rx, ry = obs.positions[o, 0] - x0, obs.positions[o, 1] - y0
            dist = max(math.hypot(rx, ry), 1e-12)
            if rx * math.cos(th0) + ry * math.sin(th0) <= 0.0:
                continue
            u = max(-(obs.velocities[o, 0] * rx + obs.velocities[o, 1] * ry) / dist, 0.0)
            margin = max(dist - obs.radii[o] - c.safe_distance, 0.0)
            cap_near = min(cap_near, -u + math.sqrt(u * u + 2.0 * r.acc * margin))
        slowest = min((float(V[s]) for s in range(n) if fwd[s]), default=0.0)
        safe = [safe[s] and float(V[s]) <= max(cap_near, slowest) + 1e-12 for s in range(n)]
    safe_back = [safe[s] and back_check[s] >= thr_d - 1e-12 for s in range(n)]
    if any(safe_back[s] and fwd[s] for s in range(n)):  # the turn-back hypothesis, when it can be met
        safe = safe_back
    adm = [safe[s] and fwd[s] for s in range(n)]
    back = [s for s in range(n) if safe[s] and not fwd[s]]
    out = {"V": [float(x) for x in V], "W": [float(x) for x in W], "admissible": adm}
    if not any(adm) and back:
        v_top = max(float(V[s]) for s in back)
        best = max((s for s in back if float(V[s]) >= v_top - 1e-12), key=lambda s: (dyn_check[s], -s))
        return {**out, "v": float(V[best]), "w": float(W[best]), "best": best}
    if not any(adm):
        static_ok = [static_check[s] >= thr_s - 1e-12 for s in range(n)]
        if len(obs.radii) and any(static_ok):
            best = max((s for s in range(n) if static_ok[s]), key=lambda s: (evade[s], -s))
            return {**out, "v": float(V[best]), "w": float(W[best]), "best": best}
        v, w = planner.brake(vel)
        return {**out, "v": v, "w": w, "best": -1}
    raw: dict[str, list[float]] = {}
    unshifted: dict[str, list[float]] = {}  # DIST before its shift (what the planner records as raw)
    for name in c.critic_names():
        vals = []
        for s in range(n):
            ex, ey, eth = ends[s]
            if name == "heading":
                da = math.atan2(target[1] - ey, target[0] - ex) - eth
                da = math.atan2(math.sin(da), math.cos(da))
                vals.append(180.0 - abs(math.degrees(da)))
            elif name == "dist":
                vals.append(min(clear_pred[s], c.dist_cap))
            elif name == "velocity":
                vals.append(float(V[s]))
            else:  # DIST, Eq. 6, shifted by its bound v_max * predict_time
                prog = math.hypot(ex - start[0], ey - start[1]) - math.hypot(x0 - start[0], y0 - start[1])
                unshifted.setdefault(name, []).append(prog)
                vals.append(max(prog + r.v_max * n_pred * c.dt, 0.0))
        raw[name] = vals
    best, best_score = -1, -math.inf
    n_adm = sum(adm)
    sums = {name: sum(raw[name][s] for s in range(n) if adm[s]) for name in raw}
    normalised = {name: [0.0] * n for name in raw}
    total = [-math.inf] * n
    for s in range(n):
        if not adm[s]:
            continue
        g = 0.0
        for name in raw:
            norm = raw[name][s] / sums[name] if sums[name] > 0 else 1.0 / n_adm
            normalised[name][s] = norm
            g += getattr(c, WEIGHT_KEYS[name]) * norm
        total[s] = g
        if g > best_score:
            best, best_score = s, g
    raw_out = {name: unshifted.get(name, raw[name]) for name in raw}
    return {
        **out,
        "v": float(V[best]),
        "w": float(W[best]),
        "best": best,
        "raw": raw_out,
        "normalised": normalised,
        "total": total,
    }
