"""Classical path-planning baselines (``control.paths``) and their evaluation harness
(``hut_mj.evaluation.pathplan``)."""

import heapq
import math

import numpy as np
import pytest

from control import paths
from hut_mj import situation
from hut_mj.evaluation import pathplan as harness
from hut_mj.suite.batched import BatchedEnv

#: a shorter task than the default (3-4 km): episodes of about 100 decisions
SHORT = dict(distance=(2000.0, 2500.0))
CLEAR = dict(distance=(1500.0, 2000.0), radars=(0, 0), sams=(0, 0))


def edge_cost(threat, u, v, weight):
    return math.hypot(u[0] - v[0], u[1] - v[1]) * (1 + weight * (threat[u] + threat[v]) / 2)


def dijkstra(threat, start, goal, weight):
    """Brute-force reference: plain Dijkstra on the same 8-connected graph."""
    height, width = threat.shape
    best = {start: 0.0}
    heap = [(0.0, start)]
    done = set()
    while heap:
        cost, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                v = (u[0] + dr, u[1] + dc)
                if (dr or dc) and 0 <= v[0] < height and 0 <= v[1] < width:
                    new = cost + edge_cost(threat, u, v, weight)
                    if new < best.get(v, math.inf):
                        best[v] = new
                        heapq.heappush(heap, (new, v))
    return best[goal]


def path_cost(threat, path, weight):
    return sum(edge_cost(threat, u, v, weight) for u, v in zip(path, path[1:]))


def check_path(path, start, goal):
    assert tuple(path[0]) == start and tuple(path[-1]) == goal
    steps = np.abs(np.diff(np.array(path), axis=0))
    assert (steps.max(axis=1) == 1).all()  # 8-connected, no repeats


def test_astar_goes_through_the_gap_of_a_wall():
    threat = np.zeros((9, 9))
    threat[:, 4] = 1.0
    threat[7, 4] = 0.0  # the gap
    start, goal = (1, 1), (1, 7)
    path, cost = paths.plan_path(threat, start, goal, threat_weight=50.0)
    check_path(path, start, goal)
    assert (7, 4) in [tuple(p) for p in path]
    assert max(threat[p] for p in path) == 0.0
    # down to the gap and back up: 3 diagonal + 3 straight steps each way
    assert cost == pytest.approx(2 * (3 * math.sqrt(2) + 3))
    assert cost == pytest.approx(dijkstra(threat, start, goal, 50.0))
    # cheap threats: straight through the wall (6 steps, two half-threat edges)
    path, cost = paths.plan_path(threat, start, goal, threat_weight=1.0)
    assert cost == pytest.approx(7.0) and all(p[0] == 1 for p in path)


@pytest.mark.parametrize("seed", range(4))
def test_astar_is_optimal_on_random_grids(seed):
    random = np.random.RandomState(seed)
    threat = random.uniform(size=(12, 15)) ** 3
    start = (int(random.randint(12)), int(random.randint(15)))
    goal = (int(random.randint(12)), int(random.randint(15)))
    for weight in (0.0, 3.0, 30.0):
        path, cost = paths.plan_path(threat, start, goal, weight)
        check_path(path, start, goal)
        assert cost == pytest.approx(path_cost(threat, path, weight))
        assert cost == pytest.approx(dijkstra(threat, start, goal, weight))


def hand_built_observation(state_columns=8):
    """A SAM site half way between the UAV (heading east at the destination) and it."""
    units = situation.Units(np.array([[1500.0, 0.0]]), np.array([900.0]), np.array([540.0]),
                            np.array([270.0]))
    frame = situation.MapFrame((1500.0, 0.0), 5000.0, 84)
    image = situation.situation_map(units, frame, (0.0, 0.0), (3000.0, 0.0))
    state = np.array([3000.0, 0.0, 3000.0, 0.0, 25.0, 0.0, 1.0, 0.0])[:state_columns]
    return dict(situation=np.tile(image, (1, 1, 4)), state=state), image[..., 0]


@pytest.mark.parametrize("columns", [8, 6])
def test_astar_detours_around_a_sam_site(columns):
    observation, red = hand_built_observation(columns)
    uav, goal = paths.locate(observation["situation"])
    assert uav == (42.0, 16.0) and goal == (42.0, 67.0)
    assert red[42, 16:68].max() == 255  # the straight line crosses the no-escape zone
    planner = paths.AStar()
    path = planner.plan(observation)[0]
    check_path(path, (42, 16), (42, 67))
    kill_zone_edge = situation.T_DETECT * 255
    assert max(red[p] for p in path) < kill_zone_edge
    # the straight line flies on; A* turns off towards one side of the site
    assert paths.StraightLine()(observation) == 1
    assert abs(math.degrees(planner.bearings(observation)[0])) > 10
    assert planner(observation) in (0, 2)


def test_straight_line_arrives_without_threats():
    result = harness.evaluate(paths.StraightLine(), 4, 0, CLEAR)
    figures = result["per_episode"]
    assert all(figures["arrived"]) and result["summary"]["success_rate"] == 1.0
    assert figures["threat_exposure"] == [0.0] * 4 and figures["radar_time"] == [0.0] * 4
    # nearly the straight-line length (start heading within 0.5 rad of the destination)
    for length, decisions in zip(figures["path_length"], figures["decisions"]):
        assert length < 2000.0 and length == pytest.approx(25.0 * decisions, rel=0.02)


def test_circling_times_out():
    class Circle:
        def reset(self):
            pass

        def __call__(self, observation):
            return np.zeros(len(observation["state"]), int)

    result = harness.evaluate(Circle(), 2, 0, CLEAR)
    figures = result["per_episode"]
    assert figures["timed_out"] == [True, True] and not any(figures["arrived"])
    assert figures["decisions"] == [int(1.5 * 2000 / 25)] * 2
    assert result["summary"]["timed_out_rate"] == 1.0


@pytest.fixture(scope="module")
def compared():
    return harness.compare({"straight": paths.StraightLine(), "astar": paths.AStar()}, 4, 0, SHORT)


def test_astar_is_less_exposed_than_the_straight_line(compared):
    exposure = {name: sum(compared["results"][name]["per_episode"]["threat_exposure"])
                for name in compared["policies"]}
    # measured: 3.6 s against 46 s on these seeds (and under half on every seed group tried)
    assert exposure["astar"] < 0.5 * exposure["straight"]
    summary = {name: compared["results"][name]["summary"] for name in compared["policies"]}
    assert summary["astar"]["success_rate"] >= summary["straight"]["success_rate"]
    assert summary["astar"]["sam_time"]["mean"] < summary["straight"]["sam_time"]["mean"]


def test_evaluate_figures_are_consistent(compared):
    assert compared["seeds"] == [0, 1, 2, 3]
    for name in compared["policies"]:
        result = compared["results"][name]
        figures = result["per_episode"]
        assert all(len(values) == 4 for values in figures.values())
        for i in range(4):
            outcomes = figures["arrived"][i] + figures["shot_down"][i] + figures["timed_out"][i]
            assert outcomes == 1
            assert figures["threat_exposure"][i] >= 0
            assert 0 < figures["decisions"][i] <= 1.5 * 2500 / 25
            zones = figures["radar_time"][i] + figures["sam_time"][i]
            assert zones <= figures["decisions"][i] * result["decision_interval"]
            assert figures["episode_return"][i] == pytest.approx(
                -2 * figures["radar_time"][i] - 4 * figures["sam_time"][i]
                + 10 * figures["arrived"][i])
            assert figures["path_length"][i] == pytest.approx(25.0 * figures["decisions"][i],
                                                              rel=0.02)
        summary = result["summary"]
        assert summary["success_rate"] == pytest.approx(np.mean(figures["arrived"]))
        assert summary["threat_exposure"]["mean"] == pytest.approx(
            np.mean(figures["threat_exposure"]))
    table = harness.format_table(compared)
    assert "straight" in table and "astar" in table and "seeds 0..3" in table


def test_evaluate_is_deterministic(compared):
    again = harness.evaluate(paths.AStar(), 4, 0, SHORT)
    first = compared["results"]["astar"]
    assert again["per_episode"] == first["per_episode"]
    assert again["summary"] == first["summary"]


@pytest.mark.parametrize("make", [paths.StraightLine, paths.AStar])
def test_batched_and_single_observations_give_the_same_actions(make):
    policy = make()
    env = BatchedEnv("pathplan", "navigate", 3, seed=7, task_kwargs=SHORT)
    step = env.reset()
    for _ in range(40):
        batched = policy(step.observation)
        assert batched.shape == (3,) and batched.dtype.kind == "i"
        single = [policy({key: value[i] for key, value in step.observation.items()})
                  for i in range(3)]
        assert all(isinstance(a, int) for a in single)
        assert batched.tolist() == single
        step = env.step(batched)


def test_bad_arguments():
    policy = paths.StraightLine()
    for episodes in (0, -1, 2.5, "4"):
        with pytest.raises(ValueError, match="episodes"):
            harness.evaluate(policy, episodes, 0)
    with pytest.raises(ValueError, match="seed"):
        harness.evaluate(policy, 2, -1)
    with pytest.raises(ValueError, match="policy"):
        harness.evaluate(object(), 2, 0)
    with pytest.raises(ValueError, match="non-empty"):
        harness.compare({}, 2, 0)
    with pytest.raises(ValueError, match="threat_weight"):
        paths.AStar(threat_weight=-1.0)
    with pytest.raises(ValueError, match="lookahead"):
        paths.AStar(lookahead=0.0)
    with pytest.raises(ValueError, match="gain"):
        paths.StraightLine(gain=0.0)
    with pytest.raises(ValueError, match="outside"):
        paths.plan_path(np.zeros((5, 5)), (0, 0), (5, 0))
    with pytest.raises(ValueError, match="state"):
        policy(dict(state=np.zeros(3)))
    with pytest.raises(ValueError, match="situation"):
        paths.AStar()(dict(state=np.zeros(6)))
