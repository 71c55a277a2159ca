"""Mission domain: the paper's HUT test mission (sec. 6.1) for the whole team.

| | |
|---|---|
| scene | the paper's team: ``MAV``, ``UAVz1``, ``UAVzd1`` (Formation1), ``UAVz2``, ``UAVzd2`` (Formation2), under the autopilot, starting at the base in two formations |
| red team | 2 critical targets at 2 of the 4 task locations TL1..TL4 (one per enemy area A1..A4, 5-9 km from the base), each area defended by a SAM site and a radar station placed by a seeded generator |
| action | per aircraft (roll setpoint rad, speed setpoint m/s, altitude setpoint m, fire): flat (20,); fire < 0 holds fire, fire = k in 0..11 launches one missile at unit k (targets 0-1, SAMs 2-5, radars 6-9 are not attackable); bounds per aircraft |
| missiles | 2 per armed aircraft (MAV, UAV_ZD; UAV_Z carries none). Hit model [design]: in range (4 km) and the unit alive, P(hit) = 0.9 (1 - d / 4 km)^0.5, drawn with the task's random state; a critical target needs 2 hits, a SAM 1 |
| observation | ``aircraft`` (5, 9): x, y, altitude, course, airspeed, roll, alive, missiles left, Ts at the aircraft; ``units`` (10, 6): x, y, kind (0 target, 1 SAM, 2 radar), alive, hits, radar range; ``counters`` (5, 2): radar-zone and SAM-zone entries; ``task_locations`` (4, 2) |
| reward | +10 per critical target destroyed, +2 per SAM destroyed, -10 per UAV lost, -50 if the MAV is lost; each decision -0.01 per aircraft inside a SAM kill zone |
| termination | both targets destroyed (discount 0, success), MAV lost (discount 0, failure), every aircraft lost; time limit 600 s |
| shoot-down | each decision, each aircraft, from the combined threat of the living SAMs: P = 1 - (1 - Ts)^(dt / 30 s) |
| decision interval | 1 s |

A lost aircraft keeps flying its last setpoints (its wreck is not modelled) but takes no part.
Task: ``hut``. This is the world the planner and the arbiter drive.
"""

from __future__ import annotations

import collections
import math

import numpy as np
from dm_control.utils import containers
from dm_env import specs

import hut_mj
from hut_mj import situation
from hut_mj.suite import threats
from hut_mj.suite.core import DecisionResult, TaskCore, make_environment

SUITE = containers.TaggedTasks()

MISSILE_RANGE = 4000.0
HIT_PROBABILITY = 0.9
HITS_TO_DESTROY = {0: 2, 1: 1}  # target, SAM
EXPOSURE = 30.0
TARGET_REWARD, SAM_REWARD, UAV_LOSS, MAV_LOSS, SAM_ZONE_COST = 10.0, 2.0, -10.0, -50.0, -0.01
AREAS = 4
TARGET, SAM, RADAR = 0, 1, 2
BASE_ALTITUDE = (600.0, 560.0, 580.0, 520.0, 540.0)  # MAV, UAVz1, UAVzd1, UAVz2, UAVzd2
TEAM_SPEED = 36.0  # inside every airframe's band


class Mission(TaskCore):
    """The team mission (see the module docstring)."""

    aircraft = hut_mj.TEAM
    decision_interval = 1.0
    time_limit = 600.0

    def __init__(self):
        self.names = [n for n, _ in self.aircraft]
        envelopes = {a: hut_mj.find_aircraft(hut_mj.load_airframe(a)).envelope
                     for _, a in self.aircraft}
        self.envelopes = [envelopes[a] for _, a in self.aircraft]
        self.missiles0 = np.array([e.missiles for e in self.envelopes])
        self._n = 0

    def action_spec(self):
        lo, hi = [], []
        for envelope in self.envelopes:
            lo += [-math.radians(45), envelope.speed_min, 100.0, -1.0]
            hi += [math.radians(45), envelope.speed_max, 3000.0, 2 * AREAS + 1]
        return specs.BoundedArray((4 * len(self.names),), float, lo, hi, name="team")

    def observation_spec(self):
        n = len(self.names)
        return collections.OrderedDict(
            aircraft=specs.Array((n, 9), float, "aircraft"),
            units=specs.Array((2 + 2 * AREAS, 6), float, "units"),
            counters=specs.Array((n, 2), float, "counters"),
            task_locations=specs.Array((AREAS, 2), float, "task_locations"))

    # ------------------------------------------------------------------ episode

    def _allocate(self, n: int) -> None:
        if self._n == n:
            return
        self._n = n
        k = len(self.names)
        u = 2 + 2 * AREAS
        self.unit_xy = np.zeros((n, u, 2))
        self.unit_kind = np.tile(np.array([TARGET] * 2 + [SAM] * AREAS + [RADAR] * AREAS), (n, 1))
        self.unit_alive = np.ones((n, u), bool)
        self.unit_hits = np.zeros((n, u))
        self.radar_range = np.zeros((n, u))
        self.kill_radius = np.zeros((n, u))
        self.no_escape = np.zeros((n, u))
        self.locations = np.zeros((n, AREAS, 2))
        self.alive = np.ones((n, k), bool)
        self.missiles = np.tile(self.missiles0, (n, 1))
        self.counters = np.zeros((n, k, 2))
        self.inside = np.zeros((n, k, 2), bool)

    def initialize(self, world, copies, randoms):
        self._allocate(world.n)
        for copy, random in zip(copies, randoms):
            heading = random.uniform(-math.pi, math.pi)  # direction of the enemy zone
            locations = []
            for area in range(AREAS):
                angle = heading + (area - 1.5) * 0.5 + random.uniform(-0.1, 0.1)
                locations.append(random.uniform(5000, 9000) * np.array([math.cos(angle),
                                                                         math.sin(angle)]))
            locations = np.array(locations)
            targets = random.choice(AREAS, 2, replace=False)
            xy = [locations[t] for t in targets]
            rr, rm, rk = [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]
            sam_xy, radar_xy = [], []
            for area in range(AREAS):  # a SAM and a radar defend each task location
                for store in (sam_xy, radar_xy):
                    angle = random.uniform(-math.pi, math.pi)
                    offset = random.uniform(400, 1200) * np.array([math.cos(angle),
                                                                   math.sin(angle)])
                    store.append(locations[area] + offset)
            for area in range(AREAS):
                radar = random.uniform(*threats.SAM_RANGE)
                rr.append(radar)
                rm.append(threats.SAM_KILL_FRACTION * radar)
                rk.append(threats.SAM_NO_ESCAPE_FRACTION * radar)
            for area in range(AREAS):
                rr.append(random.uniform(*threats.RADAR_RANGE))
                rm.append(0.0)
                rk.append(0.0)
            self.unit_xy[copy] = np.array(xy + sam_xy + radar_xy)
            self.radar_range[copy], self.kill_radius[copy] = rr, rm
            self.no_escape[copy] = rk
            self.locations[copy] = locations
            self.unit_alive[copy] = True
            self.unit_hits[copy] = 0
            self.alive[copy] = True
            self.missiles[copy] = self.missiles0
            self.counters[copy] = 0
            self.inside[copy] = False
            # two formations either side of the MAV, flying towards the enemy zone
            c, s = math.cos(heading), math.sin(heading)
            for i, (name, _) in enumerate(self.aircraft):
                side = (0.0, 150.0, 250.0, -150.0, -250.0)[i]
                back = (0.0, -100.0, -150.0, -100.0, -150.0)[i]
                x, y = back * c - side * s, back * s + side * c
                world.place(copy, name, x, y, BASE_ALTITUDE[i], heading, TEAM_SPEED)
        roll = np.zeros((world.n, len(self.names)))
        world.command(roll, TEAM_SPEED, np.array(BASE_ALTITUDE))
        self._fire = np.full((world.n, len(self.names)), -1)

    def units(self, copy: int, alive_sams_only: bool = False) -> situation.Units:
        mask = self.kill_radius[copy] > 0 if alive_sams_only else self.radar_range[copy] > 0
        mask = mask & self.unit_alive[copy]
        return situation.Units(self.unit_xy[copy][mask], self.radar_range[copy][mask],
                               self.kill_radius[copy][mask], self.no_escape[copy][mask])

    # ------------------------------------------------------------------ stepping

    def apply_action(self, world, action):
        a = action.reshape(world.n, len(self.names), 4)
        world.command(a[..., 0], a[..., 1], a[..., 2])
        self._fire = np.rint(a[..., 3]).astype(int)

    def after_decision(self, world, randoms):
        k = len(self.names)
        xy = world.field("position")[..., :2]
        reward = np.zeros(world.n)
        terminal = np.zeros(world.n, bool)
        discount = np.ones(world.n)
        for i, random in enumerate(randoms):
            # weapons: each aircraft may fire one missile per decision
            for j in range(k):
                unit = self._fire[i, j]
                if not self.alive[i, j] or unit < 0 or self.missiles[i, j] <= 0:
                    continue
                self.missiles[i, j] -= 1
                if self.unit_kind[i, unit] == RADAR or not self.unit_alive[i, unit]:
                    continue  # wasted
                distance = np.linalg.norm(self.unit_xy[i, unit] - xy[i, j])
                p_hit = HIT_PROBABILITY * math.sqrt(max(0.0, 1 - distance / MISSILE_RANGE))
                if random.uniform() < p_hit:
                    self.unit_hits[i, unit] += 1
                    if self.unit_hits[i, unit] >= HITS_TO_DESTROY[self.unit_kind[i, unit]]:
                        self.unit_alive[i, unit] = False
                        reward[i] += TARGET_REWARD if self.unit_kind[i, unit] == TARGET else SAM_REWARD
            # zone entries and shoot-downs
            radar, sam = situation.in_zones(xy[i], self.units(i))
            entered = np.stack([radar, sam], axis=-1) & ~self.inside[i] & self.alive[i][:, None]
            self.counters[i] += entered
            self.inside[i] = np.stack([radar, sam], axis=-1)
            sams = self.units(i, alive_sams_only=True)
            p_kill = threats.shoot_down_probability(situation.combined_threat(xy[i], sams),
                                                    self.decision_interval, EXPOSURE)
            draws = random.uniform(size=k)
            shot = self.alive[i] & (draws < p_kill)
            reward[i] += SAM_ZONE_COST * np.sum(sam & self.alive[i])
            for j in np.flatnonzero(shot):
                self.alive[i, j] = False
                reward[i] += MAV_LOSS if j == 0 else UAV_LOSS
            success = not self.unit_alive[i, :2].any()
            if success or not self.alive[i, 0] or not self.alive[i].any():
                terminal[i], discount[i] = True, 0.0
        return DecisionResult(reward, terminal, discount)

    def observation(self, world):
        xy = world.field("position")
        threat = np.stack([situation.combined_threat(xy[i, :, :2], self.units(i, True))
                           for i in range(world.n)])
        aircraft = np.concatenate([xy, world.field("course")[..., None],
                                   world.field("airspeed")[..., None], world.field("roll")[..., None],
                                   self.alive[..., None], self.missiles[..., None],
                                   threat[..., None]], axis=-1)
        units = np.concatenate([self.unit_xy, self.unit_kind[..., None], self.unit_alive[..., None],
                                self.unit_hits[..., None], self.radar_range[..., None]], axis=-1)
        return collections.OrderedDict(aircraft=aircraft.astype(float), units=units.astype(float),
                                       counters=self.counters.copy(),
                                       task_locations=self.locations.copy())


@SUITE.add("benchmarking")
def hut(random=None, environment_kwargs=None, **task_kwargs):
    """The team destroys two critical targets in defended areas with minimal losses."""
    return make_environment(Mission(**task_kwargs), random, environment_kwargs)


CORES = {"hut": lambda **kw: Mission(**kw)}
