"""Times the MuJoCo + Python peer (peer.py) and ameoba on the same scene, one after the
other, and prints the ratio, with the bare `mj_step` figure beside it.

    python3 benches/peer/compare.py [--ameoba target/release/ameoba] [--passes 3]

(`benches/peer/run.sh` makes a venv with MuJoCo from PyPI and runs this.) The scene is
the prototype's steady turn, `scenes/prototype-turn-half-pi.toml`: beta = pi/2, both
belts at 1 m/s, 10 s. Each figure is the fastest of `--passes` passes, in milliseconds
of one core per simulated second; this machine's timings vary by a third.
"""

import argparse
import pathlib
import re
import subprocess
import sys
import time

import mujoco

import peer

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
from figures import keep as keep_entry  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENE = ROOT / "scenes" / "prototype-turn-half-pi.toml"
SIM_S = 10.0


def best(f, passes):
    out = None
    times = []
    for _ in range(passes):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return min(times), out


def ameoba_ms_per_s(binary, passes, sets):
    args = [str(binary), "bench", str(SCENE), "--passes", str(passes)]
    for s in sets:
        args += ["--set", s]
    text = subprocess.run(args, check=True, capture_output=True, text=True).stdout
    ms = float(re.search(r"([0-9.]+) ms per simulated s", text).group(1))
    radius = None
    run = subprocess.run(
        [str(binary), "run", str(SCENE), "--json"] + sum([["--set", s] for s in sets], []),
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    m = re.search(r'"radius_m":([0-9.eE+-]+)', run)
    if m:
        radius = float(m.group(1))
    return ms, radius


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ameoba", default=str(ROOT / "target" / "release" / "ameoba"))
    ap.add_argument("--passes", type=int, default=3)
    ap.add_argument("--json", help="also keep the figures as entry `peer` of this figures file "
                    "(docs/data/timings.json), with the command, the machine and the date")
    a = ap.parse_args()
    steps = int(round(SIM_S / 0.001))
    t_peer, (r_peer, _) = best(lambda: peer.steady_turn(SIM_S, 4.0), a.passes)
    t_bare, _ = best(lambda: peer.bare_steps(steps), a.passes)
    implicit_ms, r_impl = ameoba_ms_per_s(a.ameoba, a.passes, [])
    explicit_ms, r_expl = ameoba_ms_per_s(a.ameoba, a.passes, ["sim.integrator=explicit", "sim.dt_s=0.001"])
    peer_ms = 1e3 * t_peer / SIM_S
    bare_ms = 1e3 * t_bare / SIM_S
    print(f"scene: {SCENE.relative_to(ROOT)} ({SIM_S:g} s simulated); MuJoCo {mujoco.__version__}, "
          f"Python {sys.version.split()[0]}; fastest of {a.passes} passes, ms of one core per simulated s")
    print(f"{'':44} {'ms/s':>8} {'radius (m)':>11}")
    print(f"{'MuJoCo + Python track forces (1 ms, implicitfast)':44} {peer_ms:8.3f} {r_peer:11.5f}")
    print(f"{'MuJoCo bare mj_step, no custom forces (1 ms)':44} {bare_ms:8.3f} {'':>11}")
    print(f"{'ameoba, default (implicit, 5 ms)':44} {implicit_ms:8.3f} {r_impl:11.5f}")
    print(f"{'ameoba, explicit, 1 ms':44} {explicit_ms:8.3f} {r_expl:11.5f}")
    print(f"ratio MuJoCo + Python / ameoba default: {peer_ms / implicit_ms:.1f}; "
          f"/ ameoba explicit 1 ms: {peer_ms / explicit_ms:.1f}; "
          f"ameoba default against bare mj_step: {implicit_ms / bare_ms:.2f} x its time")
    if a.json:
        path = pathlib.Path(a.json)
        keep_entry(path if path.is_absolute() else ROOT / path, "peer",
                   "bash benches/peer/run.sh" + (f" --passes {a.passes}" if a.passes != 3 else "")
                   + f" --json {a.json}", {
            "workload": f"{SCENE.relative_to(ROOT)}, {SIM_S:g} s simulated, in both",
            "mujoco": mujoco.__version__,
            "mujoco_python_ms_per_s": peer_ms, "mujoco_step_s": 0.001,
            "mujoco_bare_ms_per_s": bare_ms,
            "ameoba_ms_per_s": implicit_ms, "ameoba_step_s": 0.005,
            "ameoba_explicit_1ms_ms_per_s": explicit_ms,
            "ratio": peer_ms / implicit_ms, "ratio_explicit_1ms": peer_ms / explicit_ms,
            "ameoba_over_bare": implicit_ms / bare_ms,
            "radius_mujoco_m": r_peer, "radius_ameoba_m": r_impl,
        })


if __name__ == "__main__":
    main()
