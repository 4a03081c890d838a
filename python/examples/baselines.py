"""Baselines on a fixed set of seeded corridors (seeds 0 to N-1 of Corridor-v0): the
expert (each corner's turn chosen by the optimiser, driven by the drive controller)
against a policy trained by train_cem.py. Prints one table and writes it as JSON, and
plots the policy's learning curve.

    python python/examples/baselines.py --policy policy.npz --curve curve.csv \\
        --out baselines.json --plot learning-curve.png
"""

import argparse
import csv
import json
import platform
import time

import numpy as np

import ameoba
import ameoba.gym  # noqa: F401
import gymnasium

from train_cem import Linear, rollout


def summarise(name: str, res: dict, wall_s: float) -> dict:
    ok = res["success"] > 0.5
    return {
        "controller": name,
        "corridors": int(len(ok)),
        "success_rate": float(ok.mean()),
        # Over the corridors it got through: a failed episode's energy and time say little.
        "mean_electrical_j": float(res["electrical_j"][ok].mean()) if ok.any() else None,
        "mean_time_s": float(res["time_s"][ok].mean()) if ok.any() else None,
        "mean_progress_fraction": float(np.mean(res["progress_m"] / res["length_m"])),
        "wall_s": round(wall_s, 1),
    }


MARK, END = "<!-- baselines -->", "<!-- /baselines -->"


def render_table(meta: dict) -> str:
    """The baselines as the markdown table docs/PYTHON.md holds between its markers."""
    out = [f"Measured by `{meta['command']}` on {meta['machine']}, {meta['date']} "
           f"(energy and time: {meta['energy and time']}):", "",
           "| controller | corridors | success rate | motor energy (J) | time (s) | progress (fraction of the centreline) |",
           "|---|---|---|---|---|---|"]
    for r in meta["rows"]:
        e = "-" if r["mean_electrical_j"] is None else f"{r['mean_electrical_j']:.1f}"
        t = "-" if r["mean_time_s"] is None else f"{r['mean_time_s']:.1f}"
        out.append(f"| {r['controller']} | {r['corridors']} | {r['success_rate']:.2f} | {e} | {t} | "
                   f"{r['mean_progress_fraction']:.2f} |")
    return "\n".join(out)


def write_doc(path: str, meta: dict) -> None:
    text = open(path, encoding="utf-8").read()
    a, b = text.index(MARK) + len(MARK), text.index(END)
    with open(path, "w", encoding="utf-8") as f:
        f.write(text[:a] + "\n" + render_table(meta) + "\n" + text[b:])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--corridors", type=int, default=100)
    p.add_argument("--policy", default="policy.npz")
    p.add_argument("--curve", default="curve.csv")
    p.add_argument("--time-limit-s", type=float, default=40.0)
    p.add_argument("--threads", type=int, default=0)
    p.add_argument("--out", default="baselines.json")
    p.add_argument("--plot", default="learning-curve.png")
    p.add_argument("--doc", help="also write the table into this markdown file, between its markers")
    args = p.parse_args()
    seeds = list(range(args.corridors))
    n = len(seeds)
    make = lambda **kw: gymnasium.make_vec(  # noqa: E731
        "ameoba.gym:Corridor-v0", num_envs=n, vectorization_mode="vector_entry_point",
        threads=args.threads, time_limit_s=args.time_limit_s, **kw)

    rows = []
    t = time.perf_counter()
    expert = make(expert=True)
    space = expert.single_observation_space
    dummy = Linear(space.low, space.high)
    res = rollout(expert, dummy, np.zeros((n, dummy.size)), seeds)
    rows.append(summarise("expert: the optimiser's turns (drive controller)", res, time.perf_counter() - t))
    expert.close()

    trained = np.load(args.policy)
    t = time.perf_counter()
    envs = make()
    res = rollout(envs, Linear(space.low, space.high), np.tile(trained["mean"], (n, 1)), seeds)
    rows.append(summarise("learned: linear policy, cross-entropy method", res, time.perf_counter() - t))
    envs.close()

    print(f"{'controller':52} {'success':>8} {'energy (J)':>11} {'time (s)':>9} {'progress':>9}")
    for r in rows:
        e = "-" if r["mean_electrical_j"] is None else f"{r['mean_electrical_j']:.1f}"
        s = "-" if r["mean_time_s"] is None else f"{r['mean_time_s']:.1f}"
        print(f"{r['controller']:52} {r['success_rate']:8.2f} {e:>11} {s:>9} {r['mean_progress_fraction']:9.2f}")

    curve = list(csv.DictReader(open(args.curve)))
    meta = {
        "command": "python baselines.py " + " ".join(
            f"--{k.replace('_', '-')} {v}" for k, v in vars(args).items() if v is not None and k != "doc"),
        "machine": f"{platform.machine()}, {platform.system()}, {__import__('os').cpu_count()} cores",
        "date": time.strftime("%Y-%m-%d"),
        "ameoba": ameoba.__version__,
        "energy and time": "means over the corridors the controller got through",
        "rows": rows,
        "learning_curve_generations": len(curve),
    }
    with open(args.out, "w") as f:
        json.dump(meta, f, indent=2)
        f.write("\n")
    if args.doc:
        write_doc(args.doc, meta)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    steps = [int(r["env_steps"]) / 1e6 for r in curve]
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    ax[0].plot(steps, [float(r["mean_return"]) for r in curve], label="population mean")
    ax[0].plot(steps, [float(r["best_return"]) for r in curve], label="best member")
    ax[0].set_xlabel("environment steps (millions)")
    ax[0].set_ylabel("return per episode (training reward)")
    ax[0].legend()
    ax[0].grid(alpha=0.3)
    ax[1].plot(steps, [float(r["mean_success"]) for r in curve], label="population, training corridors")
    ax[1].axhline(rows[0]["success_rate"], color="k", ls="--", label=f"expert on the {n} test corridors")
    ax[1].axhline(rows[1]["success_rate"], color="C3", ls=":", label=f"learned mean on the {n} test corridors")
    ax[1].set_xlabel("environment steps (millions)")
    ax[1].set_ylabel("success rate")
    ax[1].set_ylim(-0.02, 1.02)
    ax[1].legend(fontsize=8)
    ax[1].grid(alpha=0.3)
    fig.suptitle("Corridor-v0: cross-entropy method, linear policy (numpy only)")
    fig.tight_layout()
    fig.savefig(args.plot, dpi=110)
    print(f"wrote {args.out} and {args.plot}")


if __name__ == "__main__":
    main()
