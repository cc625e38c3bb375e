"""Tests of the batting Python package: the dicts are the command line's JSON, the errors its
messages, and the filter and planner do physics (ballistic flight, the target reached)."""

import json
import math
import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

import batting

REPO = pathlib.Path(__file__).resolve().parents[3]
BUILTINS = ["paper-ellipse", "paper-polygon", "pingpong", "hexagon"]


def cli_binary():
    """The `batting` command: $BATTING_BIN, the workspace's release build, or PATH."""
    for candidate in (
        os.environ.get("BATTING_BIN"),
        REPO / "target" / "release" / "batting",
        shutil.which("batting"),
    ):
        if candidate and pathlib.Path(candidate).is_file():
            return str(candidate)
    return None


def run_cli(*args, stdin=None):
    exe = cli_binary()
    if exe is None:
        pytest.skip("the batting binary is not built (cargo build --release -p batting-cli)")
    return subprocess.run(
        [exe, *args], input=stdin, capture_output=True, text=True, check=False
    )


def ballistic(state, dt, g=9.8):
    """The drag-free flight of eq. (11)."""
    (x, y), (vx, vy) = state["position"], state["velocity"]
    return {
        "position": [x + vx * dt, y + vy * dt - 0.5 * g * dt * dt],
        "angle": state["angle"] + state["angular_velocity"] * dt,
        "velocity": [vx, vy - g * dt],
        "angular_velocity": state["angular_velocity"],
    }


def throw_of(name):
    t = batting.scenario(name)["throw"]
    return {
        "position": t["position"],
        "angle": t["angle"],
        "velocity": t["velocity"],
        "angular_velocity": t["angular_velocity"],
    }


# --- plan ------------------------------------------------------------------------------


@pytest.mark.parametrize("name", BUILTINS)
def test_plan_is_exactly_the_cli_json(name):
    out = run_cli("plan", "--json", "--scenario", name)
    assert out.returncode in (0, 3), out.stderr
    assert batting.plan(name) == json.loads(out.stdout)


def test_plan_of_a_dict_and_of_a_file_equal_the_builtin(tmp_path):
    spec = batting.scenario("paper-polygon")
    by_name = batting.plan("paper-polygon")
    assert batting.plan(spec) == by_name
    path = tmp_path / "polygon.json"
    path.write_text(json.dumps(spec))
    assert batting.plan(str(path)) == by_name
    assert batting.plan(path) == by_name  # os.PathLike
    toml = REPO / "scenarios" / "paper-polygon.toml"
    assert batting.plan(str(toml)) == by_name


def test_default_plan_reaches_the_target():
    p = batting.plan()
    assert p["status"] == "planned" and p["scenario"] == "paper-ellipse"
    # The planned post-impact flight passes through the target (eq. (12)).
    assert p["miss_distance"] < 1e-6
    (x0, y0), (vx, vy) = p["object_at_impact"]["position"], p["object_after"]["velocity"]
    dt = p["arrival_time"] - p["hit_time"]
    reached = ballistic(
        {"position": [x0, y0], "angle": 0.0, "velocity": [vx, vy], "angular_velocity": 0.0},
        dt,
    )["position"]
    assert math.dist(reached, p["target"]) < 1e-6


def test_unreachable_target_is_an_infeasible_answer_not_an_error():
    spec = batting.scenario("paper-ellipse")
    spec["target"] = [60.0, 0.0]
    p = batting.plan(spec)
    assert p["status"] == "infeasible"
    assert p["reason"]["summary"]


@pytest.mark.parametrize(
    "mutate, needle",
    [
        (lambda s: s.update(restitution=1.5), "invalid `restitution`"),
        (lambda s: s["object"].update(mass=-1.0), "invalid `object.mass`"),
        (lambda s: s.pop("target"), "missing field `target`"),
        (lambda s: s.update(colour="red"), "unknown field `colour`"),
        (lambda s: s.update(gravity="strong"), "scenario.gravity: "),
    ],
)
def test_bad_scenario_dicts_raise_value_error_naming_the_field(mutate, needle):
    spec = batting.scenario("pingpong")
    mutate(spec)
    with pytest.raises(ValueError, match=needle) as e:
        batting.plan(spec)
    assert "\n" not in str(e.value)


def test_errors_are_the_cli_messages(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\ntarget = [1, 1]\n[arm]\nfoo = 1\n')
    for arg in ["no-such-scenario", str(tmp_path / "missing.toml"), str(bad)]:
        out = run_cli("plan", "--scenario", arg)
        assert out.returncode == 2
        with pytest.raises(ValueError) as e:
            batting.plan(arg)
        assert out.stderr.strip() == f"error: {e.value}"
    with pytest.raises(ValueError, match="expected a built-in name, a path or a dict"):
        batting.plan(42)


# --- impact ----------------------------------------------------------------------------

CASE = {
    "impact_model": "rigid",
    "restitution": 0.8,
    "arm_state": {"theta": [0.219, 1.479], "theta_dot": [0.525, -4.884]},
    "object": {
        "mass": 0.0175,
        "inertia": 2.67e-5,
        "position": [0.55, 0.58275],
        "velocity": [-3.0, -2.91],
        "angular_velocity": 10.0,
    },
    "contact": {"point": [0.4798, 0.5643], "normal": [0.992, 0.127]},
}


def test_impact_is_exactly_the_cli_json():
    out = run_cli("impact", "--json", stdin=json.dumps(CASE))
    assert out.returncode == 0, out.stderr
    assert batting.impact(CASE) == json.loads(out.stdout)


def test_impact_obeys_the_impulse_and_restitution_laws():
    r = batting.impact(CASE)
    n = np.array(CASE["contact"]["normal"]) / np.linalg.norm(CASE["contact"]["normal"])
    m = CASE["object"]["mass"]
    dv = np.array(r["object_after"]["velocity"]) - np.array(CASE["object"]["velocity"])
    # The object's momentum changes by the normal impulse along n.
    assert np.allclose(dv * m, r["impulse"] * n, atol=1e-12)
    # Energetic restitution: released energy = e² × the energy stored in compression.
    assert r["released_energy"] == pytest.approx(0.8**2 * r["max_energy"], rel=1e-9)
    assert r["normal_velocity_after"] > 0 > r["normal_velocity_before"]


def test_bad_impact_case_raises_the_cli_message():
    case = json.loads(json.dumps(CASE))
    case["object"]["mass"] = 0.0
    out = run_cli("impact", "--json", stdin=json.dumps(case))
    with pytest.raises(ValueError, match="invalid `object.mass`") as e:
        batting.impact(case)
    assert out.returncode == 2 and out.stderr.strip() == f"error: {e.value}"


# --- Camera and Ekf ----------------------------------------------------------------------


def test_camera_projection_round_trips():
    cam = batting.Camera()
    for point in [(1.5, 0.5), (0.0, -0.8), (3.2, 1.7)]:
        pixel = cam.project(point)
        assert cam.in_image(pixel)
        assert np.allclose(cam.unproject(pixel), point, atol=1e-9)
    times = cam.frame_times(0.0, 0.1)
    assert np.allclose(np.diff(times), 1 / cam.settings["frame_rate"])


def feed(ekf, cam, throw, times, rng=None, sigma=0.0, angle=False):
    for t in times:
        truth = ballistic(throw, t)
        u, v = cam.project(truth["position"])
        if rng is not None:
            u, v = u + rng.normal(0, sigma), v + rng.normal(0, sigma)
        ekf.push(t, (u, v), truth["angle"] if angle else None)


def test_exact_frames_of_a_ballistic_flight_give_its_state():
    throw = throw_of("pingpong")
    cam = batting.Camera({"pixel_noise": 0.0})
    ekf = batting.Ekf("pingpong", camera=cam, drag=0.0)
    assert ekf.state is None and ekf.covariance is None
    times = cam.frame_times(0.0, 0.2)
    feed(ekf, cam, throw, times)
    assert ekf.frames == len(times) and ekf.converged and not ekf.track_angle
    truth = ballistic(throw, ekf.time)
    est = ekf.state
    assert math.dist(est["position"], truth["position"]) < 1e-6
    assert math.dist(est["velocity"], truth["velocity"]) < 1e-5
    assert np.allclose(ekf.mean[:4], [*truth["position"], *truth["velocity"]], atol=1e-5)
    p = ekf.covariance
    assert p.shape == (6, 6) and np.allclose(p, p.T)
    assert np.all(np.linalg.eigvalsh(p) > 0)
    later, p_later = ekf.predict(ekf.time + 0.2)
    assert math.dist(later["position"], ballistic(throw, ekf.time + 0.2)["position"]) < 1e-5
    assert np.trace(p_later) > np.trace(p)  # prediction adds process noise


def test_noisy_frames_give_an_estimate_within_its_covariance():
    throw = throw_of("hexagon")
    cam = batting.Camera()  # 0.5 px noise
    ekf = batting.Ekf("hexagon", camera=cam, drag=0.0)
    assert ekf.track_angle
    rng = np.random.default_rng(7)
    feed(ekf, cam, throw, cam.frame_times(0.0, 0.25), rng, 0.5, angle=True)
    assert ekf.converged
    truth = ballistic(throw, ekf.time)
    err = ekf.mean - np.array([*truth["position"], *truth["velocity"], truth["angle"],
                               truth["angular_velocity"]])
    nees = err @ np.linalg.solve(ekf.covariance, err)
    assert nees < 30.0  # χ²(6) exceeds 22.5 with probability 1e-3


def test_bad_frames_raise_and_leave_the_filter_unchanged():
    ekf = batting.Ekf("pingpong")
    ekf.push(0.0, (1000.0, 500.0))
    for t, pixel, needle in [
        (float("nan"), (1.0, 1.0), "invalid `t`"),
        (0.01, (float("inf"), 1.0), "invalid `pixel`"),
        (0.0, (1.0, 1.0), "capture order"),
        (-1.0, (1.0, 1.0), "capture order"),
    ]:
        with pytest.raises(ValueError, match=needle):
            ekf.push(t, pixel)
    assert ekf.frames == 1
    with pytest.raises(ValueError, match="invalid `drag`"):
        batting.Ekf("pingpong", drag=-1.0)
    with pytest.raises(ValueError, match="unknown field `fps`"):
        batting.Ekf("pingpong", camera={"fps": 100})
    with pytest.raises(ValueError, match="ekf.init_frames"):
        batting.Ekf("pingpong", ekf={"init_frames": 1})


# --- Planner -----------------------------------------------------------------------------


def test_planner_default_is_the_scenario_plan():
    planner = batting.Planner("hexagon")
    assert planner.last_plan is None
    assert planner.plan() == batting.plan("hexagon")
    assert planner.last_plan == batting.plan("hexagon")
    assert planner.target == tuple(batting.scenario("hexagon")["target"])


def test_planning_from_the_filter_matches_planning_from_the_truth():
    """A user's loop: frames -> Ekf -> Planner, against the plan from the true state."""
    name = "pingpong"
    throw = throw_of(name)
    cam = batting.Camera({"pixel_noise": 0.0})
    ekf = batting.Ekf(name, camera=cam, drag=0.0)
    planner = batting.Planner(name)
    feed(ekf, cam, throw, cam.frame_times(0.0, 0.1))
    assert ekf.converged
    from_estimate = planner.plan(ekf.state, ekf.time)
    from_truth = batting.Planner(name).plan(ballistic(throw, ekf.time), ekf.time)
    assert from_estimate["status"] == from_truth["status"] == "planned"
    assert from_estimate["hit_time"] == pytest.approx(from_truth["hit_time"], abs=1e-9)
    assert from_estimate["energy"] == pytest.approx(from_truth["energy"], abs=1e-6)
    # Replanning from a later estimate still aims at the target.
    feed(ekf, cam, throw, cam.frame_times(0.1 + 1e-6, 0.15))
    again = planner.replan(ekf.state, ekf.time)
    assert again["status"] == "planned" and again["miss_distance"] < 1e-6
    assert planner.last_plan == again


def test_planner_rejects_bad_states():
    planner = batting.Planner()
    good = throw_of("paper-ellipse")
    with pytest.raises(ValueError, match="invalid `state.velocity`"):
        planner.plan({**good, "velocity": [float("nan"), 0.0]}, 0.0)
    with pytest.raises(ValueError, match="missing field `position`"):
        planner.plan({"velocity": [1.0, 0.0]}, 0.0)
    with pytest.raises(ValueError, match="invalid `now`"):
        planner.plan(good, float("inf"))


def test_the_readme_example_runs():
    text = (REPO / "README.md").read_text()
    start = text.index("## From Python")
    block = text[start:].split("```python\n", 1)[1].split("```", 1)[0]
    env = {}
    exec(compile(block, "README.md", "exec"), env)
    assert env["plan"]["status"] == "planned" and env["ekf"].converged


# --- trials ------------------------------------------------------------------------------

MEASURED = {"elapsed_s", "trials_per_s", "threads", "plan_latency_us"}


def test_trials_summary_and_columns_are_the_cli_run(tmp_path):
    trace = tmp_path / "trace.jsonl"
    out = run_cli("trials", "--object", "hexagon", "--n", "12", "--seed", "5", "--json",
                  "--trace", str(trace))
    assert out.returncode == 0, out.stderr
    cli = json.loads(out.stdout)
    r = batting.trials("hexagon", n=12, seed=5, threads=1)
    per = r.pop("per_trial")
    assert set(r) == set(cli)
    assert r["policy"] == cli["policy"] == "replan"  # the default loop, in both
    assert {k: v for k, v in r.items() if k not in MEASURED} == {
        k: v for k, v in cli.items() if k not in MEASURED
    }
    lines = [json.loads(line) for line in trace.read_text().splitlines()]
    assert list(per["index"]) == [line["index"] for line in lines]
    assert list(per["outcome"]) == [line["outcome"] for line in lines]
    miss = [np.nan if line["miss_distance"] is None else line["miss_distance"] for line in lines]
    assert np.array_equal(per["miss_distance"], np.array(miss), equal_nan=True)
    assert per["throw.position"].shape == (12, 2)
    hit = [np.nan if line["plan"] is None else line["plan"]["hit_time"] for line in lines]
    assert np.array_equal(per["plan.hit_time"], np.array(hit), equal_nan=True)
    # The counts are the outcomes' tallies.
    for key, count in r["outcomes"].items():
        assert int(np.sum(per["outcome"] == key)) == count


def test_trials_do_not_depend_on_threads_and_reject_bad_options():
    a = batting.trials(n=6, seed=2, threads=1, noise=2.0)
    b = batting.trials(n=6, seed=2, threads=2, noise="2")
    assert np.array_equal(a["per_trial"]["miss_distance"], b["per_trial"]["miss_distance"],
                          equal_nan=True)
    for kwargs, needle in [
        ({"n": 0}, "invalid `n`"),
        ({"policy": "best"}, "invalid `policy`"),
        ({"noise": -1}, "invalid `noise`"),
        ({"drag": "maybe"}, "invalid `drag`"),
        ({"world": "moon"}, "world"),
        ({"aim": "sideways"}, "aim"),
        ({"object": "teapot"}, "unknown scenario `teapot`"),
    ]:
        with pytest.raises(ValueError, match=needle):
            batting.trials(**kwargs)


def test_trials_replan_during_swing_is_the_command_line_switch():
    # Default on, as on the command line; off matches `--replan-during-swing off`.
    for flag, on in [("on", True), ("off", False)]:
        out = run_cli("trials", "--object", "pingpong", "--n", "6", "--seed", "4", "--json",
                      "--policy", "replan", "--replan-during-swing", flag)
        assert out.returncode == 0, out.stderr
        cli = json.loads(out.stdout)
        r = batting.trials("pingpong", n=6, seed=4, policy="replan",
                           replan_during_swing=on, threads=1)
        r.pop("per_trial")
        assert r["replan_during_swing"] is cli["replan_during_swing"] is on
        assert {k: v for k, v in r.items() if k not in MEASURED} == {
            k: v for k, v in cli.items() if k not in MEASURED
        }
    assert batting.trials(n=1, seed=4, threads=1)["replan_during_swing"] is True


def test_trials_take_the_world_and_the_aim_of_the_command_line():
    out = run_cli("trials", "--object", "pingpong", "--n", "8", "--seed", "3", "--json",
                  "--world", "drag,magnus", "--aim", "drag-free")
    assert out.returncode == 0, out.stderr
    cli = json.loads(out.stdout)
    r = batting.trials("pingpong", n=8, seed=3, world="drag,magnus", aim="drag-free", threads=1)
    r.pop("per_trial")
    assert r["world"] == cli["world"] == ["drag", "magnus"]
    assert r["aim"] == cli["aim"] == "drag-free"
    assert {k: v for k, v in r.items() if k not in MEASURED} == {
        k: v for k, v in cli.items() if k not in MEASURED
    }
