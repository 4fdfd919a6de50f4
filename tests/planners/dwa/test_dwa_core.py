"""DWA core: kinematics, the dynamic window, critics and normalisation, configs and their errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planners.dwa.config import DWAConfig, RobotLimits, SimConfig, split_overrides
from planners.dwa.critics import CriticInput, shift_sum_normalise, sum_normalise
from planners.dwa.critics.heading import heading
from planners.dwa.critics.progress import path_progress
from planners.dwa.planner import DWAPlanner, Obstacles, default_config, make_local_planner
from planners.dwa.window import arc, axis_samples, dynamic_window, sample_window, step
from planners.dwa.world import BoundaryDistanceField
from planners.params import ParamError, with_overrides
from tests.oracles_dwa import naive_step

PAPER = RobotLimits()


# ------------------------------------------------------------------------------------------- kinematics
def test_arc_half_circle_hand_worked():
    # v = 1, ω = 0.5: radius 2, centre (0, 2); after π s a quarter turn to (2, 2) facing +y, after 2π s a
    # half turn to (0, 4) facing -x
    x, y, th = arc(0.0, 0.0, 0.0, np.float64(1.0), np.float64(0.5), np.array([math.pi, 2 * math.pi]))
    assert x == pytest.approx([2.0, 0.0], abs=1e-12)
    assert y == pytest.approx([2.0, 4.0], abs=1e-12)
    assert th == pytest.approx([math.pi / 2, math.pi], abs=1e-12)


def test_arc_quarter_circle_clockwise_hand_worked():
    # facing +y, turning right at 1 rad/s with v = 1 (radius 1, centre (1, 0)): after π/2 s at (1, 1) facing +x
    x, y, th = step(0.0, 0.0, math.pi / 2, 1.0, -1.0, math.pi / 2)
    assert (x, y, th) == pytest.approx((1.0, 1.0, 0.0), abs=1e-12)


def test_arc_straight_line_and_small_omega_limit():
    x, y, th = arc(1.0, 2.0, math.pi / 4, np.float64(2.0), np.float64(0.0), np.float64(1.5))
    assert (float(x), float(y), float(th)) == pytest.approx(
        (1.0 + 3.0 / math.sqrt(2), 2.0 + 3.0 / math.sqrt(2), math.pi / 4), abs=1e-12
    )
    # a tiny ω is continuous with the straight line (no 0/0 blow-up)
    x2, y2, _ = arc(1.0, 2.0, math.pi / 4, np.float64(2.0), np.float64(1e-12), np.float64(1.5))
    assert (float(x2), float(y2)) == pytest.approx((float(x), float(y)), abs=1e-9)


def test_arc_matches_fine_euler_integration():
    rng = np.random.default_rng(0)
    for _ in range(20):
        v, w, th0 = rng.uniform(0, 1), rng.uniform(-0.5, 0.5), rng.uniform(-3, 3)
        x = y = 0.0
        th = th0
        n = 20000
        h = 3.0 / n
        for _ in range(n):  # midpoint rule
            x += v * h * math.cos(th + 0.5 * w * h)
            y += v * h * math.sin(th + 0.5 * w * h)
            th += w * h
        ex, ey, _ = arc(0.0, 0.0, th0, np.float64(v), np.float64(w), np.float64(3.0))
        assert (float(ex), float(ey)) == pytest.approx((x, y), abs=1e-6)


# ------------------------------------------------------------------------------------------- window
def test_dynamic_window_paper_values():
    # v = 0.5, ω = 0.1, dt = 0.1: ±0.01 m/s and ±0.057 rad/s
    assert dynamic_window(0.5, 0.1, PAPER, 0.1) == pytest.approx((0.49, 0.51, 0.043, 0.157))
    # clipped by the limits
    assert dynamic_window(1.0, 0.23, PAPER, 0.1) == pytest.approx((0.99, 1.0, 0.173, 0.23))
    assert dynamic_window(0.0, -0.23, PAPER, 0.1) == pytest.approx((0.0, 0.01, -0.23, -0.173))


def test_axis_samples_resolution_and_edges():
    s = axis_samples(-0.057, 0.057, 0.0, 0.0175)
    expected = np.array([-0.057, -0.0525, -0.035, -0.0175, 0.0, 0.0175, 0.035, 0.0525, 0.057])
    assert s == pytest.approx(expected)
    # a window narrower than the resolution still offers both edges and the current value
    assert axis_samples(0.49, 0.51, 0.5, 0.03) == pytest.approx([0.49, 0.5, 0.51])


@pytest.mark.parametrize("v,w", [(0.0, 0.0), (0.5, 0.2), (1.0, -0.23), (0.995, 0.2299), (0.003, -0.1)])
def test_samples_stay_in_window_and_limits(v, w):
    V, W = sample_window(v, w, PAPER, 0.1)
    v_lo, v_hi, w_lo, w_hi = dynamic_window(v, w, PAPER, 0.1)
    vs, ws = V, W  # lower-case names: ruff reads upper-case ones as constants
    assert (vs >= v_lo - 1e-15).all() and (vs <= v_hi + 1e-15).all()
    assert (ws >= w_lo - 1e-15).all() and (ws <= w_hi + 1e-15).all()
    assert (np.abs(V - v) <= PAPER.acc * 0.1 + 1e-12).all()
    assert (np.abs(W - w) <= PAPER.ang_acc * 0.1 + 1e-12).all()
    assert (vs >= 0).all() and (vs <= PAPER.v_max).all() and (np.abs(ws) <= PAPER.w_max + 1e-15).all()
    # consecutive samples are never further apart than the resolution
    assert np.diff(np.unique(V)).max(initial=0) <= PAPER.v_res + 1e-12
    assert np.diff(np.unique(W)).max(initial=0) <= PAPER.w_res + 1e-12


# ------------------------------------------------------------------------------------------- critics
def _ci(**kw) -> CriticInput:
    base = dict(
        v=np.zeros(1),
        w=np.zeros(1),
        end_x=np.zeros(1),
        end_y=np.zeros(1),
        end_th=np.zeros(1),
        clearance=np.ones(1),
        cur=(0.0, 0.0),
        start=(0.0, 0.0),
        target=(1.0, 0.0),
    )
    base.update(kw)
    return CriticInput(**base)


def test_heading_critic_hand_worked():
    # end at the origin; target straight ahead, 90° left, behind, 45° right
    ci = _ci(
        end_x=np.zeros(4),
        end_y=np.zeros(4),
        end_th=np.array([0.0, 0.0, math.pi, math.pi / 4]),
        target=(1.0, 0.0),
    )
    assert heading(ci) == pytest.approx([180.0, 180.0, 0.0, 135.0])
    ci = _ci(end_x=np.array([0.0]), end_y=np.array([0.0]), end_th=np.array([0.0]), target=(0.0, 5.0))
    assert heading(ci) == pytest.approx([90.0])


def test_DIST_critic_eq6_hand_worked():
    # start (0, 0), robot at (3, 4) (5 from start); end points 13, 5 and 0 from the start
    ci = _ci(end_x=np.array([5.0, 4.0, 0.0]), end_y=np.array([12.0, 3.0, 0.0]), cur=(3.0, 4.0))
    assert path_progress(ci) == pytest.approx([8.0, 0.0, -5.0])


def test_sum_normalise_eq5_and_degenerate_cases():
    adm = np.array([True, True, False, True])
    out = sum_normalise(np.array([1.0, 3.0, 100.0, 0.0]), adm)
    assert out == pytest.approx([0.25, 0.75, 0.0, 0.0])
    # all zero over the admissible set: uniform, still sums to 1
    out = sum_normalise(np.array([0.0, 0.0, 5.0, 0.0]), adm)
    assert out == pytest.approx([1 / 3, 1 / 3, 0.0, 1 / 3])
    with pytest.raises(ValueError):
        sum_normalise(np.array([-1.0, 1.0, 0.0, 0.0]), adm)
    out = shift_sum_normalise(np.array([-2.0, 0.0, 9.0, 2.0]), adm)
    assert out == pytest.approx([0.0, 2 / 6, 0.0, 4 / 6])


# ------------------------------------------------------------------------------------------- one step
def _cluttered():
    blocked = np.zeros((12, 12), dtype=bool)
    blocked[6, 3:9] = True  # a wall ahead and left of the robot
    blocked[2:5, 8] = True
    return blocked


def _step(planner: DWAPlanner, vel=(0.4, 0.05), pose=(5.0, 4.6, 0.0), moving=True, obs_vx=0.2):
    field = BoundaryDistanceField(_cluttered(), 10)
    obs = Obstacles(
        static=lambda x, y: field(x, y),
        positions=np.array([[7.75, 4.0]]) if moving else np.zeros((0, 2)),
        # ahead of the robot: the dynamic_horizon check (the obstacle going on, or turning back) rejects the
        # samples that would stop too close to it
        velocities=np.array([[obs_vx, 0.0]]) if moving else np.zeros((0, 2)),
        radii=np.array([0.3]) if moving else np.zeros(0),
    )
    return planner.step(pose, vel, obs, target=(10.0, 10.0), start=(1.0, 1.0)), field, obs


def test_normalised_terms_sum_to_one_over_admissible_set():
    planner = make_local_planner("improved-dwa")
    sr, _, _ = _step(planner)
    adm = sr.admissible
    assert 0 < adm.sum() < len(adm), "the scenario must have both admissible and inadmissible samples"
    assert set(sr.normalised) == {"heading", "dist", "velocity", "DIST"}
    for name, vals in sr.normalised.items():
        assert vals[adm].sum() == pytest.approx(1.0), name
        assert (vals[~adm] == 0).all(), name
    # independent check of one term: velocity_normal = v / Σ v over the admissible set (Eq. 5)
    assert sr.normalised["velocity"][adm] == pytest.approx(sr.samples_v[adm] / sr.samples_v[adm].sum())
    # inadmissible samples are exactly those whose check horizon gets closer than the bars
    # (reversing samples are for evasion only; the turn-back hypothesis counts when some sample meets it)
    bad = (sr.static_check < sr.thr_static - 1e-12) | (sr.dyn_check < sr.thr_dyn - 1e-12)
    bad |= sr.samples_v < 0
    if sr.cautious:
        bad |= sr.back_check < sr.thr_dyn - 1e-12
    assert (bad == ~adm).all()
    assert sr.best >= 0 and adm[sr.best]
    assert sr.total[sr.best] == pytest.approx(sr.total[adm].max())


def test_weighted_sum_is_eq7():
    planner = make_local_planner("improved-dwa")
    sr, _, _ = _step(planner)
    c = planner.config
    expect = (
        c.alpha * sr.normalised["heading"]
        + c.beta * sr.normalised["dist"]
        + c.gamma * sr.normalised["velocity"]
        + c.delta * sr.normalised["DIST"]
    )
    assert sr.total[sr.admissible] == pytest.approx(expect[sr.admissible])


@pytest.mark.parametrize(
    "critic,key", [("heading", "alpha"), ("dist", "beta"), ("velocity", "gamma"), ("DIST", "delta")]
)
def test_weight_zero_removes_a_critic(critic, key):
    full = with_overrides(default_config("improved-dwa"), {key: 0.0})
    without = with_overrides(
        default_config("improved-dwa"), {"critics": ",".join(n for n in full.critic_names() if n != critic)}
    )
    a, _, _ = _step(DWAPlanner("a", PAPER, full))
    b, _, _ = _step(DWAPlanner("b", PAPER, without))
    assert (a.admissible == b.admissible).all()
    assert a.total[a.admissible] == pytest.approx(b.total[b.admissible], abs=1e-15)
    assert a.best == b.best


def test_a_weight_changes_the_choice():
    # the zero-weight test above has teeth: the critics really do disagree in this scene
    heading_only = with_overrides(default_config("dwa"), {"beta": 0.0, "gamma": 0.0})
    dist_only = with_overrides(default_config("dwa"), {"alpha": 0.0, "gamma": 0.0})
    a, _, _ = _step(DWAPlanner("h", PAPER, heading_only))
    b, _, _ = _step(DWAPlanner("d", PAPER, dist_only))
    assert a.best != b.best


@pytest.mark.parametrize("predict_dynamic", [False, True])
@pytest.mark.parametrize("local", ["dwa", "improved-dwa"])
def test_vectorised_step_equals_naive_loop(local, predict_dynamic):
    cfg = with_overrides(default_config(local), {"predict_dynamic": predict_dynamic})
    planner = DWAPlanner(local, PAPER, cfg)
    rng = np.random.default_rng(3)
    for i in range(12):
        pose = (rng.uniform(3, 8), rng.uniform(1.5, 5.0), rng.uniform(-3, 3))
        vel = (rng.uniform(0, 1), rng.uniform(-0.23, 0.23))
        # the obstacle moving away and coming at the robot (which exercises the dynamic_horizon check)
        sr, field, obs = _step(planner, vel=vel, pose=pose, obs_vx=0.2 if i % 2 else -0.2)
        v, w, best = naive_step(planner, field, 1.0, pose, vel, obs, (10.0, 10.0), (1.0, 1.0))
        assert best == sr.best
        assert (v, w) == pytest.approx((sr.v, sr.w), abs=1e-12)


def test_nothing_admissible_brakes_within_window():
    # facing a wall 0.3 m away at full speed: nothing is admissible, so brake as hard as the window allows
    blocked = np.zeros((10, 10), dtype=bool)
    blocked[:, 6] = True
    field = BoundaryDistanceField(blocked, 10)
    planner = make_local_planner("dwa")
    sr = planner.step(
        (5.0, 5.0, 0.0), (1.0, 0.1), Obstacles(static=lambda x, y: field(x, y)), (9.0, 5.0), (0.0, 0.0)
    )
    assert sr.best == -1 and sr.mode == "brake" and not sr.admissible.any()
    assert sr.v == pytest.approx(0.99)
    assert sr.w == pytest.approx(0.1 * 0.99)


def test_braking_horizon_covers_stopping_distance():
    planner = make_local_planner("dwa")
    n = planner.check_steps(np.array([0.0, 0.5, 1.0]))
    # max(3 s, dt + v / (2 a)): 3 s, 3 s, 5.1 s -> 30, 30, 51 steps of 0.1 s
    assert n.tolist() == [30, 30, 51]
    off = DWAPlanner("x", PAPER, with_overrides(default_config("dwa"), {"braking": False}))
    assert off.check_steps(np.array([1.0])).tolist() == [30]


# ------------------------------------------------------------------------------------------- configs
def test_paper_defaults():
    r, d = RobotLimits(), default_config("improved-dwa")
    assert (r.v_max, r.w_max, r.acc, r.ang_acc, r.v_res, r.w_res) == (1.0, 0.23, 0.1, 0.57, 0.03, 0.0175)
    assert (d.predict_time, d.safe_distance, d.alpha, d.beta, d.gamma) == (3.0, 0.65, 0.25, 0.14, 0.23)
    assert default_config("dwa").critic_names() == ("heading", "dist", "velocity")
    assert d.critic_names() == ("heading", "dist", "velocity", "DIST")


@pytest.mark.parametrize(
    "key,value",
    [
        ("alpha", "-0.1"),
        ("beta", "nan"),
        ("gamma", float("nan")),
        ("delta", -1),
        ("v_res", 0),
        ("w_res", "0"),
        ("predict_time", 0),
        ("dt", 0),
        ("safe_distance", 0),
        ("critics", "heading,foo"),
        ("critics", ""),
        ("critics", "dist,dist"),
        ("v_max", "inf"),
        ("sensor_range", 0),
        ("timeout", -5),
        ("no_such_key", 1),
    ],
)
def test_bad_settings_name_the_key(key, value):
    with pytest.raises(ParamError) as e:
        split_overrides({key: value})
    assert str(e.value).startswith(f"{key}:")
    assert "\n" not in str(e.value)


def test_bad_direct_construction():
    with pytest.raises(ParamError, match=r"^alpha:"):
        DWAConfig(alpha=float("nan"))
    with pytest.raises(ParamError, match=r"^beta:"):
        DWAConfig(beta=-1.0)
    with pytest.raises(ParamError, match=r"^v_res:"):
        RobotLimits(v_res=0.0)
    with pytest.raises(ParamError, match=r"^predict_time:"):
        DWAConfig(predict_time=0.0)
    with pytest.raises(ParamError, match=r"^critics:.*unknown critic 'speed'"):
        DWAConfig(critics="heading,speed")
    with pytest.raises(ParamError, match=r"^v_min:"):
        RobotLimits(v_min=2.0)
    with pytest.raises(ParamError, match=r"^local:"):
        make_local_planner("vfh")


def test_split_overrides_routes_keys():
    r, d, s = split_overrides(
        {"v_max": "0.5", "delta": "0.3", "sensor_range": "4", "predict_dynamic": "true"}
    )
    assert (r.v_max, d.delta, s.sensor_range, d.predict_dynamic) == (0.5, 0.3, 4.0, True)
    assert SimConfig().sensor_range == 6.0


@pytest.mark.parametrize("local", ["dwa", "improved-dwa"])
def test_dynamic_horizon_rejects_waiting_in_an_oncoming_obstacles_way(local):
    # a robot at rest in open space; a worker 3.5 m to its side walks straight at it at 0.5 m/s (it arrives
    # in ~6 s, after the 3 s prediction and the short braking horizon of a robot at rest). The paper's check
    # (obstacles where they are now) admits every sample; the 8 s check against the worker's motion admits
    # none, and the step evades. The vectorised step and the loop oracle agree on both.
    field = BoundaryDistanceField(np.zeros((12, 12), dtype=bool), 10)
    obs = Obstacles(
        static=lambda x, y: field(x, y),
        positions=np.array([[6.0, 2.5]]),
        velocities=np.array([[0.0, 0.5]]),
        radii=np.array([0.3]),
    )
    # With the escape manoeuvres on (the default), speeding up eastward gets the robot out of the worker's way
    # in time, whichever forward sample it starts with.
    pose, vel = (6.0, 6.0, 0.0), (0.0, 0.0)
    for h, escape, expect in ((0.0, False, "all"), (8.0, False, "none"), (8.0, True, "escape")):
        cfg = with_overrides(default_config(local), {"dynamic_horizon": h, "dynamic_escape": escape})
        planner = DWAPlanner(local, PAPER, cfg)
        sr = planner.step(pose, vel, obs, target=(10.0, 6.0), start=(1.0, 6.0))
        # a moving obstacle is in sight, so the window includes reversing samples (evasion only): the
        # critics' admissible set is the forward samples
        forward = sr.samples_v >= 0.0
        assert forward.sum() < len(sr.samples_v)
        n_adm = int(sr.admissible.sum())
        if expect == "all":
            assert n_adm == forward.sum() and sr.mode == "dwa"
        elif expect == "none":
            assert n_adm == 0 and sr.mode == "evade"
        else:  # admitted by the escape alone: holding any of them fails (the case above)
            assert n_adm == forward.sum() and sr.mode == "dwa" and sr.v > 0
        v, w, best = naive_step(planner, field, 1.0, pose, vel, obs, (10.0, 6.0), (1.0, 6.0))
        assert best == sr.best and (v, w) == pytest.approx((sr.v, sr.w), abs=1e-12)


# ------------------------------------------------------------------------ beyond the paper: moving obstacles
def test_approach_cap_hand_worked():
    # robot at the origin heading +x; a worker 5 m ahead (centre), radius 0.35, walking at it at 0.2 m/s.
    # margin = 5 - 0.35 - 0.65 = 4 m; the cap solves v²/(2·0.1) + 0.2·v/0.1 = 4: v = -0.2 + sqrt(0.04 + 0.8)
    planner = make_local_planner("dwa")
    ahead = Obstacles(
        static=lambda x, y: np.full(np.shape(x), 10.0),
        positions=np.array([[5.0, 0.0]]),
        velocities=np.array([[-0.2, 0.0]]),
        radii=np.array([0.35]),
    )
    assert planner.approach_cap((0.0, 0.0, 0.0), ahead) == pytest.approx(-0.2 + math.sqrt(0.84))
    # moving away: no closing speed, only the margin counts
    away = Obstacles(ahead.static, ahead.positions, np.array([[0.3, 0.0]]), ahead.radii)
    assert planner.approach_cap((0.0, 0.0, 0.0), away) == pytest.approx(math.sqrt(0.8))
    # behind the robot: no cap
    assert planner.approach_cap((0.0, 0.0, math.pi), ahead) == math.inf


def _corridor_field():
    blocked = np.zeros((9, 20), dtype=bool)
    blocked[2, :] = True  # walls at y = 2 and y = 6: a corridor 3 cells wide, no room to dodge sideways
    blocked[6, :] = True
    return BoundaryDistanceField(blocked, 10)


@pytest.mark.parametrize("local", ["dwa", "improved-dwa"])
def test_a_robot_at_rest_backs_away_from_a_head_on_worker(local):
    # a worker walks straight down the corridor at the robot (at rest, facing it): no forward sample is
    # admissible, and the evasion backs up; without reversing it can only creep forward into it
    field = _corridor_field()
    obs = Obstacles(
        static=lambda x, y: field(x, y),
        positions=np.array([[8.0, 4.0]]),
        velocities=np.array([[-0.4, 0.0]]),
        radii=np.array([0.4]),
    )
    pose, vel = (5.0, 4.0, 0.0), (0.0, 0.0)
    planner = make_local_planner(local)
    sr = planner.step(pose, vel, obs, target=(15.0, 4.0), start=(1.0, 4.0))
    assert sr.mode == "evade" and sr.v < 0.0
    assert sr.v >= -PAPER.acc * planner.config.dt - 1e-12  # within the dynamic window
    v, w, best = naive_step(planner, field, 1.0, pose, vel, obs, (15.0, 4.0), (1.0, 4.0))
    assert best == sr.best and (v, w) == pytest.approx((sr.v, sr.w), abs=1e-12)
    no_reverse = DWAPlanner(local, RobotLimits(v_reverse=0.0), planner.config)
    sr0 = no_reverse.step(pose, vel, obs, target=(15.0, 4.0), start=(1.0, 4.0))
    assert (sr0.samples_v >= 0.0).all() and sr0.v >= 0.0


def test_following_a_patrol_keeps_room_for_it_to_turn_back():
    # the robot follows a trolley (0.15 m/s, moving away) 2.3 m ahead (centres) at the same speed. Under a
    # constant-velocity prediction speeding up is safe; if the trolley turned back now it would not be, and
    # the turn-back hypothesis (a preference, met here by holding the speed) rejects it
    field = _corridor_field()
    obs = Obstacles(
        static=lambda x, y: field(x, y),
        positions=np.array([[7.3, 4.0]]),
        velocities=np.array([[0.15, 0.0]]),
        radii=np.array([0.5]),
    )
    pose, vel = (5.0, 4.0, 0.0), (0.15, 0.0)
    on = make_local_planner("improved-dwa")
    off = DWAPlanner("improved-dwa", PAPER, with_overrides(on.config, {"dynamic_reversal": False}))
    a = on.step(pose, vel, obs, target=(15.0, 4.0), start=(1.0, 4.0))
    b = off.step(pose, vel, obs, target=(15.0, 4.0), start=(1.0, 4.0))
    assert a.mode == b.mode == "dwa" and a.cautious
    assert a.v < b.v
    assert (a.back_check[a.admissible] >= a.thr_dyn - 1e-12).all()
    assert a.back_check[b.best] < a.thr_dyn  # the same window: what the planner without it chose


# ------------------------------------------------------------------------ robot preset: evading by the time to conflict
def _robot_evade_case(worker_velocity: tuple[float, float]):
    """A robot-preset DWA at rest at (6, 6) m heading +x on an empty 12 m map (0.25 m cells); a worker
    (radius 0.3 m) 5 m to its right at (6, 1) m, with the given velocity."""
    from planners.dwa.world import FieldClearance
    from planners.footprint import robot_footprint

    res = 0.25
    field = BoundaryDistanceField(np.zeros((48, 48), dtype=bool), 10)
    obs = Obstacles(
        static=FieldClearance(field, res),
        positions=np.array([[6.0, 1.0]]),
        velocities=np.array([list(worker_velocity)]),
        radii=np.array([0.3]),
        static_error=res / 10,
    )
    cfg = with_overrides(default_config("dwa"), {"preset": "robot"})
    planner = DWAPlanner("dwa", PAPER, cfg)
    s = planner.samples((6.0, 6.0, 0.0), (0.0, 0.0), obs)
    return planner, s, robot_footprint().circumscribed_radius


def test_conflict_time_hand_worked():
    # The worker walks straight at the robot at 0.5 m/s. The sample that stands still (v = 0, ω = 0) conflicts
    # when the centre distance 5 − 0.5·t less the worker's 0.3 m and the body's circumscribed radius R drops
    # below the moving bar, clearance 0.10 m (the robot is clear now): t > t* = (5 − 0.3 − R − 0.1) / 0.5;
    # the first step k·dt (0.1 s) past t*.
    planner, s, reach = _robot_evade_case((0.0, 0.5))
    t_star = (5.0 - 0.3 - reach - 0.1) / 0.5
    expect = math.floor(t_star / 0.1 + 1e-9) * 0.1 + 0.1
    still = np.flatnonzero((s.V == 0.0) & (s.W == 0.0))
    assert len(still) == 1 and s.thr_dyn == pytest.approx(0.1)
    assert planner.conflict_time(s)[still[0]] == pytest.approx(expect, abs=1e-9)
    assert 7.0 < expect < 8.0  # within the 12 s dynamic_horizon
    # walking away from the robot: no sample conflicts within the horizon
    planner, s, _ = _robot_evade_case((0.0, -0.5))
    assert np.isinf(planner.conflict_time(s)).all()


def test_robot_evade_clears_a_workers_lane_before_he_arrives():
    """yard-5, traditional DWA, seed 7 (docs/dwa.md, "Why the yard episodes fail"): the robot comes to a stop
    at (15.25, 11.25) m, in the x = 15 m lane, and a worker walks up the lane at it. Evading by the clearance
    over the braking horizon, it stood there and was struck at t = 43.0 s; evading by the latest first
    conflict, it gets out of his way and reaches the goal, never touching him."""
    from planners.dwa import simulate
    from planners.yards import yard_map

    gm = yard_map(5)
    for d in gm.dynamic:
        d.phase = None  # drawn from the seed, as bench yards does
    ep = simulate(gm, local="dwa", seed=7, config={"preset": "robot"})
    assert ep.reason == "goal" and ep.collisions == 0, ep.events[-5:]
    assert ep.min_clearance_dynamic > 0.0
    assert any(e["kind"] == "evade" for e in ep.events)  # it did have to evade
