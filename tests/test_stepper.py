"""The compiled stepper's bookkeeping: its sparse rows, its chunk buffer and
MuJoCo's stage timers."""

import os
from concurrent.futures import ThreadPoolExecutor

import mujoco
import numpy as np
import pytest

from dssa_mujoco.mj import driver, timers
from dssa_mujoco.mj.stepper import SparseRows
from dssa_mujoco.scenario import build as build_scenario
from dssa_mujoco.scenario import load_scenario
from dssa_mujoco.vehicles.kinds import simulate


def dense(rows: SparseRows, ncol: int) -> np.ndarray:
    out = np.zeros((len(rows.start) - 1, ncol))
    for i in range(len(rows.start) - 1):
        k = slice(rows.start[i], rows.start[i + 1])
        out[i, rows.index[k]] = rows.value[k]
    return out


@pytest.mark.parametrize('shape', [(0, 5), (4, 1), (7, 11)])
def test_sparse_rows_hold_every_non_zero_entry_in_column_order(shape):
    rng = np.random.default_rng(3)
    a = rng.normal(size=shape) * (rng.random(shape) < 0.3)
    if shape[0] > 1:
        a[1] = 0.0                         # an empty row
    rows = SparseRows.of(a)
    assert rows.start.dtype == rows.index.dtype == np.int64
    assert len(rows.start) == shape[0] + 1 and rows.start[-1] == np.count_nonzero(a)
    np.testing.assert_array_equal(dense(rows, shape[1]), a)
    for i in range(shape[0]):
        assert np.all(np.diff(rows.index[rows.start[i]:rows.start[i + 1]]) > 0)


@pytest.mark.parametrize('name', ['iso8608_C_60kmh', 'full_car_iso8608_C_60kmh'])
def test_short_chunks_give_the_columns_of_long_ones(monkeypatch, name):
    """The samples are views of a buffer the next chunk overwrites: what the
    columns keep of them must be copied, whatever the chunking."""
    scn, _ = load_scenario(name, overrides=['scenario.duration_s=0.5'])
    whole = simulate(scn).columns
    monkeypatch.setattr(driver, 'CHUNK_STEPS', 37)
    chunked = simulate(scn).columns
    assert whole.keys() == chunked.keys()
    for k in whole:
        np.testing.assert_array_equal(chunked[k], whole[k], err_msg=k)


def test_a_run_that_stops_keeps_every_sample_before_its_stop():
    """The loop gathers samples in tiles before they reach the buffer: a
    damper that bottoms mid-tile must still leave every sample before it."""
    no_stops = {a: {'bump_stop_travel_m': 5.0, 'rebound_stop_travel_m': 5.0}
                for a in ('front', 'rear')}
    table = {'scenario': {'kind': 'full_car', 'duration_s': 1.0},
             'road': {'type': 'step', 'speed_mps': 10.0, 'height_m': 0.4, 'start_m': 1.0,
                      'ramp_m': 0.1},
             'damper': {'mode': 'dssa'}, 'vehicle': no_stops}
    scn = build_scenario(table, 'test')
    rec = simulate(scn)
    assert not rec.complete and 'bottomed' in rec.error
    t = rec.columns['t_s']
    dt = scn.scenario.timestep_s
    np.testing.assert_allclose(np.diff(t), dt, rtol=1e-9)
    assert t[0] == 0.0
    # the samples of every step before the failing one, and none after
    assert rec.failure.time_s - dt * 1.5 < t[-1] < rec.failure.time_s
    assert len(t) % 16 != 0      # the stop fell inside a tile


def test_a_package_and_a_loop_that_disagree_on_the_recorded_block_refuse_to_step(monkeypatch):
    from dssa_mujoco.mj import library, stepper
    stepper._declare(library.load())           # they agree
    monkeypatch.setattr(stepper, 'RECORDED_BLOCK', stepper.RECORDED_BLOCK - 1)
    with pytest.raises(RuntimeError, match='rebuild'):
        stepper._declare(library.load())


def _stage_seconds(model, data):
    """MuJoCo's recorded duration of the step stage after 20 steps."""
    mujoco.mj_resetData(model, data)
    for _ in range(20):
        mujoco.mj_step(model, data)
    return data.timer[mujoco.mjtTimer.mjTIMER_STEP].duration


def test_timers_are_suspended_inside_and_restored_after_the_last_overlapping_run():
    model = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body><joint type="slide"/><geom size="0.1"/></body>'
        '</worldbody></mujoco>')
    data = mujoco.MjData(model)
    before = timers.callback()
    assert before is not None, "MuJoCo's Python bindings install a clock as mjcb_time"
    assert _stage_seconds(model, data) > 0.0
    with timers.suspended():
        with timers.suspended():            # an overlapping run
            assert timers.callback() is None
        assert timers.callback() is None     # the outer run still steps
        assert _stage_seconds(model, data) == 0.0
        assert data.timer[mujoco.mjtTimer.mjTIMER_STEP].number == 20
    assert timers.callback() == before
    assert _stage_seconds(model, data) > 0.0


def test_runs_on_threads_leave_the_timer_callback_as_it_was():
    before = timers.callback()
    scn, _ = load_scenario('iso8608_C_60kmh', overrides=['scenario.duration_s=0.5'])
    with ThreadPoolExecutor(2) as pool:
        runs = list(pool.map(lambda _: simulate(scn).columns['damper_force_N'], range(4)))
    assert timers.callback() == before
    for r in runs[1:]:
        np.testing.assert_array_equal(r, runs[0])


@pytest.mark.skipif(not hasattr(os, 'fork'), reason='fork is POSIX only')
def test_a_child_forked_inside_a_run_starts_with_the_timers_as_they_were():
    before = timers.callback()
    with timers.suspended():
        pid = os.fork()
        if pid == 0:            # the child: no run of its own, the callback back
            ok = False
            try:
                ok = timers.callback() == before
                with timers.suspended():
                    ok = ok and timers.callback() is None
                ok = ok and timers.callback() == before
            finally:
                os._exit(0 if ok else 1)
        _, status = os.waitpid(pid, 0)
        assert timers.callback() is None     # the parent's run goes on
    assert os.waitstatus_to_exitcode(status) == 0
    assert timers.callback() == before
