"""Turning radius against the configuration angle, from Python: a sweep of the
prototype's steady turn over beta, plotted beside the kinematic radius r0 (docs/MODEL.md
section 3) that the no-slip model predicts.

    python python/examples/sweep_plot.py --out radius.png
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import ameoba  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="radius-vs-beta.png", help="the plot (PNG)")
    p.add_argument("--points", type=int, default=9, help="beta values in (0.1 pi, 0.9 pi)")
    args = p.parse_args()

    scene = ameoba.Scene.load(ROOT / "scenes" / "sweeps" / "base-steady-turn.toml").set("robot.preset", "prototype")
    betas = [f"{x:.4f}pi" for x in np.linspace(0.1, 0.9, args.points)]
    sw = ameoba.sweep(scene, {"control.beta": betas}, metrics=["turn.radius_m", "turn.kinematic_r0_m", "turn.beta_rad"])
    c = sw.columns
    ok = c["status"] == "ok"
    beta_pi = c["turn.beta_rad"][ok] / np.pi
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(beta_pi, c["turn.radius_m"][ok], "o-", label="simulated (patch ground model)")
    ax.plot(beta_pi, c["turn.kinematic_r0_m"][ok], "--", label="kinematic r0 (no slip)")
    ax.set_xlabel("configuration angle beta / pi")
    ax.set_ylabel("turning radius of the link (m)")
    ax.set_title("Prototype, both belts at 1 m/s")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    for b, r, r0 in zip(beta_pi, c["turn.radius_m"][ok], c["turn.kinematic_r0_m"][ok]):
        print(f"beta {b:.3f} pi   radius {r:.3f} m   r0 {r0:.3f} m")
    print(f"wrote {args.out} ({int(ok.sum())} of {len(sw)} runs ok)")


if __name__ == "__main__":
    main()
