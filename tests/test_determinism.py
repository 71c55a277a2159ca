"""Bit-identical replays, single MjData and mujoco.batch.Batch alike; seeded turbulence."""

import re

import mujoco
import numpy as np
import pytest
from mujoco import batch as mjbatch

import hut_mj
from hut_mj import flight
from hut_mj.aero import reference
from hut_mj.trim import trim


def turbulent_model(name="uav_z", sigma=1.5, length=150.0, seed=11):
    """An airframe with turbulence switched on in its plugin config."""
    text = hut_mj.model_path(name).read_text()
    extra = (f'<config key="turbulence_sigma" value="{sigma}"/>'
             f'<config key="turbulence_length" value="{length}"/>'
             f'<config key="turbulence_seed" value="{seed}"/>')
    text = re.sub(r'(<instance name="aero">)', r"\1" + extra, text)
    return mujoco.MjModel.from_xml_string(text)


def trajectory(model, data, steps=400):
    out = []
    for _ in range(steps):
        mujoco.mj_step(model, data)
        out.append(np.concatenate([data.qpos, data.qvel, data.act, data.plugin_state]))
    return np.array(out)


def start(model, aircraft):
    data = mujoco.MjData(model)
    trim(model, aircraft, aircraft.envelope.cruise_speed).apply(model, data, aircraft)
    data.ctrl[aircraft.actuators[0]] = 0.1  # a manoeuvre, not just a steady state
    return data


def test_same_initial_state_gives_bit_identical_trajectory():
    model = turbulent_model()
    aircraft = hut_mj.find_aircraft(model)
    a = trajectory(model, start(model, aircraft))
    b = trajectory(model, start(model, aircraft))
    assert np.array_equal(a, b)
    assert np.ptp(a[:, -5]) > 0  # the gust really moved


def test_batch_matches_a_loop_of_single_simulations_bit_for_bit():
    model = turbulent_model()
    aircraft = hut_mj.find_aircraft(model)
    nsim, steps = 6, 300
    starts = []
    for i in range(nsim):
        data = start(model, aircraft)
        data.ctrl[aircraft.actuators[0]] = 0.02 * i
        adr = model.plugin_stateadr[0]
        data.plugin_state[adr + 4] = 100 + i  # a seed per simulation
        starts.append(data)
    sims = mjbatch.Batch(model, nsim=nsim, nthread=2)
    for i, data in enumerate(starts):
        sims.qpos[i], sims.qvel[i], sims.act[i] = data.qpos, data.qvel, data.act
        sims.ctrl[i], sims.plugin_state[i] = data.ctrl, data.plugin_state
    sims.step(nstep=steps)
    for i, data in enumerate(starts):
        mujoco.mj_step(model, data, nstep=steps)
        assert np.array_equal(sims.qpos[i], data.qpos), i
        assert np.array_equal(sims.qvel[i], data.qvel), i
        assert np.array_equal(sims.plugin_state[i], data.plugin_state), i
    assert not np.array_equal(sims.qpos[0], sims.qpos[1])


def test_team_scene_in_batch_matches_single():
    model = hut_mj.build_scene()
    data = mujoco.MjData(model)
    for i, aircraft in enumerate(hut_mj.aircraft_in(model)):
        condition = trim(model, aircraft, aircraft.envelope.cruise_speed, roll=0.2 * (i - 2))
        condition.apply(model, data, aircraft, position=(0, 100.0 * i, 400))
    sims = mjbatch.Batch(model, nsim=3, nthread=2)
    sims.qpos[:], sims.qvel[:], sims.act[:], sims.ctrl[:] = data.qpos, data.qvel, data.act, data.ctrl
    sims.step(nstep=200)
    mujoco.mj_step(model, data, nstep=200)
    for i in range(3):
        assert np.array_equal(sims.qpos[i], data.qpos)


def test_turbulence_has_its_configured_intensity_and_correlation():
    """First-order Gauss-Markov gusts: standard deviation sigma, autocorrelation exp(-V tau / L),
    measured over 16 seeds x 400 s of cruise (about 500 correlation times)."""
    sigma, length, nsim = 1.5, 150.0, 16
    model = turbulent_model(sigma=sigma, length=length, seed=5)
    aircraft = hut_mj.find_aircraft(model)
    adr = model.plugin_stateadr[0]
    data = start(model, aircraft)
    data.ctrl[aircraft.actuators[0]] = data.act[0]
    sims = mjbatch.Batch(model, nsim=nsim, nthread=2)
    sims.qpos[:], sims.qvel[:], sims.act[:], sims.ctrl[:] = data.qpos, data.qvel, data.act, data.ctrl
    sims.plugin_state[:] = data.plugin_state
    sims.plugin_state[:, adr + 4] = np.arange(nsim)  # one seed each
    every = 20  # 0.1 s
    gusts = []
    for _ in range(4000):
        sims.step(nstep=every)
        gusts.append(sims.plugin_state[:, adr:adr + 3].copy())
    gusts = np.array(gusts)  # (time, sim, axis)
    assert np.std(gusts, axis=(0, 1)) == pytest.approx([sigma] * 3, rel=0.1)
    lag = 10  # 1 s
    x = gusts - gusts.mean(axis=0)
    rho = np.sum(x[:-lag] * x[lag:]) / np.sum(x * x)
    assert rho == pytest.approx(np.exp(-aircraft.envelope.cruise_speed * 1.0 / length), abs=0.05)
    assert not np.array_equal(gusts[:, 0], gusts[:, 1])  # seeds differ


def test_turbulence_off_by_default_and_reset_restores_the_seed():
    model = turbulent_model(seed=42)
    data = mujoco.MjData(model)
    adr = model.plugin_stateadr[0]
    assert data.plugin_state[adr + 4] == 42
    mujoco.mj_step(model, data, nstep=5)
    assert data.plugin_state[adr + 3] == 5  # counter
    mujoco.mj_resetData(model, data)
    assert data.plugin_state[adr + 3] == 0 and data.plugin_state[adr + 4] == 42
    plain = hut_mj.load_airframe("uav_z")
    assert reference.coefficients(plain, 0)["turbulence_sigma"] == 0.0
    condition, path = flight.level_flight(plain, hut_mj.find_aircraft(plain), duration=5.0)
    assert np.ptp(path.airspeed) < 1e-6
