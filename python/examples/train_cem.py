"""Trains a small policy for the corridor environment with the cross-entropy method, in
numpy alone: a linear layer and tanh from the observation (scaled by its bounds) to the
three actions. Each generation samples a population of parameter vectors around the
mean, drives every member through the same few training corridors at once in the native
vector env, and refits the mean and spread to the best quarter. It trains on a lighter
reward than the environment's default (contact 0.02 per step, energy 0.002 per J): with
the defaults the population learns to avoid the walls by hardly moving.

    python python/examples/train_cem.py --out policy.npz --curve curve.csv
"""

import argparse
import csv
import time

import numpy as np

import ameoba.gym  # noqa: F401  (registers Corridor-v0)
import gymnasium

# Training corridors are drawn from seeds far from the evaluation set's (0 to 99).
TRAIN_SEED = 1_000_000


class Linear:
    """actions = tanh(W x + b), x the observation scaled to [-1, 1] by its bounds."""

    def __init__(self, low: np.ndarray, high: np.ndarray, n_act: int = 3):
        self.mid = (high + low) / 2
        self.half = np.maximum((high - low) / 2, 1e-6)
        self.n_obs, self.n_act = len(low), n_act
        self.size = self.n_act * (self.n_obs + 1)

    def act(self, params: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """Actions of `params` (members, size) for `obs` (members, n_obs)."""
        x = (obs - self.mid) / self.half
        w = params[:, : self.n_act * self.n_obs].reshape(-1, self.n_act, self.n_obs)
        b = params[:, self.n_act * self.n_obs :]
        return np.tanh(np.einsum("mao,mo->ma", w, x) + b).astype(np.float32)


def rollout(envs, policy: Linear, params: np.ndarray, seeds: list[int]) -> dict:
    """One episode per environment: environment i in the corridor of seeds[i], driven by
    params[i]. Returns each one's return, success, motor energy and time, and the number
    of environment steps taken."""
    n = len(params)
    obs, _ = envs.reset(seed=list(seeds))
    ret = np.zeros(n)
    done = np.zeros(n, bool)
    out = {key: np.zeros(n) for key in ("success", "electrical_j", "time_s", "progress_m", "length_m")}
    steps = 0
    while not done.all():
        obs, r, term, trunc, info = envs.step(policy.act(params, obs))
        live = ~done
        steps += int(live.sum())
        ret[live] += r[live]
        ended = live & (term | trunc)
        for key in out:
            out[key][ended] = info[key][ended]
        done |= ended
    out["return"] = ret
    out["steps"] = steps
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--generations", type=int, default=40)
    p.add_argument("--population", type=int, default=32)
    p.add_argument("--corridors", type=int, default=6, help="training corridors per generation")
    p.add_argument("--time-limit-s", type=float, default=25.0)
    p.add_argument("--contact-penalty", type=float, default=0.02,
                   help="the reward's wall-contact penalty while training (the env's default: 0.1)")
    p.add_argument("--energy-weight", type=float, default=0.002,
                   help="the reward's weight on motor energy while training, 1/J (the env's default: 0.01)")
    p.add_argument("--init-std", type=float, default=0.3, help="the first generation's spread")
    p.add_argument("--threads", type=int, default=0, help="0: one per core")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="policy.npz", help="the trained mean parameters")
    p.add_argument("--curve", default="curve.csv", help="the learning curve, one row per generation")
    args = p.parse_args()

    rng = np.random.default_rng(args.seed)
    k = args.corridors
    envs = gymnasium.make_vec("ameoba.gym:Corridor-v0", num_envs=args.population * k,
                              vectorization_mode="vector_entry_point", threads=args.threads,
                              time_limit_s=args.time_limit_s, contact_penalty=args.contact_penalty,
                              energy_weight_per_j=args.energy_weight)
    space = envs.single_observation_space
    policy = Linear(space.low, space.high)
    mean = np.zeros(policy.size)
    # Start driving forward: both belts' biases at tanh^-1(0.6), the fold's at 0 (the line
    # configuration), every weight at 0.
    mean[policy.n_act * policy.n_obs : policy.n_act * policy.n_obs + 2] = np.arctanh(0.6)
    std = np.full(policy.size, args.init_std)
    n_elite = max(2, args.population // 4)
    rows = []
    t0 = time.perf_counter()
    steps = 0
    for g in range(args.generations):
        members = mean + std * rng.standard_normal((args.population, policy.size))
        # Every member meets the same k corridors, new ones each generation.
        params = np.repeat(members, k, axis=0)
        seeds = [TRAIN_SEED + g * k + j for _ in range(args.population) for j in range(k)]
        res = rollout(envs, policy, params, seeds)
        fitness = res["return"].reshape(args.population, k).mean(axis=1)
        elite = members[np.argsort(fitness)[-n_elite:]]
        mean = elite.mean(axis=0)
        std = elite.std(axis=0) + 0.02
        steps += int(res["steps"])
        success = res["success"].reshape(args.population, k).mean(axis=1)
        rows.append({
            "generation": g,
            "env_steps": steps,
            "wall_s": round(time.perf_counter() - t0, 2),
            "mean_return": float(fitness.mean()),
            "best_return": float(fitness.max()),
            "mean_success": float(success.mean()),
            "best_member_success": float(success[np.argmax(fitness)]),
        })
        r = rows[-1]
        print(f"gen {g:3d}  return mean {r['mean_return']:7.2f} best {r['best_return']:7.2f}  "
              f"success {r['mean_success']:.2f}  {steps} steps  {r['wall_s']:.1f} s", flush=True)
    envs.close()
    np.savez(args.out, mean=mean, std=std, low=space.low, high=space.high)
    with open(args.curve, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {args.out} and {args.curve}")


if __name__ == "__main__":
    main()
