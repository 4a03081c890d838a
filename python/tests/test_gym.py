"""The Gymnasium environments: the checker, determinism across processes, the vector env
against single envs, rendering and recording."""

import hashlib
import subprocess
import sys
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

import ameoba  # noqa: E402
import ameoba.gym  # noqa: E402,F401

ID = "ameoba.gym:Corridor-v0"


def actions(seed, n):
    return np.random.default_rng(seed).uniform(-1, 1, size=(n, 3)).astype(np.float32)


def test_check_env_passes_with_no_warnings():
    env = gymnasium.make(ID)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []
    assert env.action_space.shape == (3,) and env.observation_space.shape == (13 + 16,)
    assert env.observation_space.dtype == np.float32


DIGEST = """
import hashlib, numpy as np, gymnasium, ameoba.gym
env = gymnasium.make("ameoba.gym:Corridor-v0")
h = hashlib.sha256()
obs, _ = env.reset(seed=21)
h.update(obs.tobytes())
for a in np.random.default_rng(3).uniform(-1, 1, size=(300, 3)).astype(np.float32):
    obs, r, term, trunc, _ = env.step(a)
    h.update(obs.tobytes()); h.update(np.float64(r).tobytes())
    if term or trunc:
        obs, _ = env.reset()
        h.update(obs.tobytes())
print(h.hexdigest())
"""


def test_the_same_seed_and_actions_give_the_same_bits_in_another_process():
    runs = [subprocess.run([sys.executable, "-c", DIGEST], capture_output=True, text=True, check=True).stdout
            for _ in range(2)]
    # And in this one.
    env = gymnasium.make(ID)
    h = hashlib.sha256()
    obs, _ = env.reset(seed=21)
    h.update(obs.tobytes())
    for a in actions(3, 300):
        obs, r, term, trunc, _ = env.step(a)
        h.update(obs.tobytes())
        h.update(np.float64(r).tobytes())
        if term or trunc:
            obs, _ = env.reset()
            h.update(obs.tobytes())
    assert runs[0] == runs[1] == h.hexdigest() + "\n"


def test_the_vector_env_equals_single_envs_with_the_same_seeds():
    n, steps, seed = 4, 150, 7
    settings = {"time_limit_s": 1.0}  # short episodes: autoreset happens
    acts = actions(11, steps * n).reshape(steps, n, 3)
    want = np.zeros((steps + 1, n, 13 + 16), np.float32)
    want_r = np.zeros((steps, n))
    for i in range(n):
        env = gymnasium.make(ID, **settings)
        want[0, i], _ = env.reset(seed=seed + i)
        again = False
        for t in range(steps):
            if again:  # next-step autoreset: this step resets, its action unused
                want[t + 1, i], _ = env.reset()
                again = False
                continue
            want[t + 1, i], want_r[t, i], term, trunc, _ = env.step(acts[t, i])
            again = term or trunc
    for threads in (1, 2):
        envs = gymnasium.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point",
                                  threads=threads, **settings)
        assert envs.metadata["autoreset_mode"] == gymnasium.vector.AutoresetMode.NEXT_STEP
        got = np.zeros_like(want)
        got_r = np.zeros_like(want_r)
        got[0], _ = envs.reset(seed=seed)
        ended = 0
        for t in range(steps):
            got[t + 1], got_r[t], term, trunc, info = envs.step(acts[t])
            ended += int(np.sum(term | trunc))
        assert ended > 0
        assert np.array_equal(got, want), f"{threads} threads"
        assert np.array_equal(got_r, want_r)
        envs.close()


def test_rgb_array_draws_the_corridor_and_the_robot():
    env = gymnasium.make(ID, render_mode="rgb_array")
    env.reset(seed=3)
    img = env.render()
    assert img.shape == (480, 480, 3) and img.dtype == np.uint8
    colours = {tuple(c) for c in img.reshape(-1, 3)}
    assert (40, 100, 200) in colours and (235, 140, 30) in colours and (40, 40, 40) in colours


def test_rerun_mode_records_each_episode(tmp_path):
    target = str(tmp_path / "ep{episode}.rrd")
    env = gymnasium.make(ID, render_mode="rerun", rerun_target=target, time_limit_s=0.5)
    for _ in range(2):
        env.reset(seed=5)
        done = False
        while not done:
            _, _, term, trunc, _ = env.step(np.array([1, 1, 0], np.float32))
            done = term or trunc
    env.close()
    for k in (0, 1):
        rows = ameoba.read_rrd(tmp_path / f"ep{k}.rrd")
        # 0.5 s at 50 Hz: 25 frames and the initial state.
        assert rows["/world/robot/link"] == 26


def test_bad_settings_and_actions_raise_with_the_field():
    with pytest.raises(ameoba.SceneError, match="`rays`"):
        gymnasium.make(ID, rays=0)
    with pytest.raises(ameoba.SceneError, match="unknown setting `ray`"):
        gymnasium.make(ID, ray=3)
    env = gymnasium.make(ID)
    env.reset(seed=0)
    with pytest.raises(ameoba.SceneError, match=r"action\[1\]"):
        env.step(np.array([0, np.nan, 0], np.float32))
