"""The Python package's speed, every figure measured in this one run and printed as one
table (docs/PYTHON.md, "Speed"):

- Scene.run() against `ameoba run` on the same scene (best of several, wall time);
- a single Corridor-v0 stepped from Python against Gymnasium's BipedalWalker-v3 (Box2D,
  10-ray lidar), with gymnasium.utils.performance.benchmark_step;
- the native vector env at 1 and 2 threads (64 environments);
- the resident memory of a process holding a 64-environment vector env;
- how soon Ctrl-C stops a long run.

    pip install "gymnasium[box2d]==1.4.0"    # BipedalWalker-v3
    python benches/python.py [--json OUT]
"""

import os

# numpy's OpenBLAS threads spin after a BLAS call and take a core from the vector env's
# threads; the measurement is of ameoba, so they are kept to one.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
import pathlib
import platform
import signal
import subprocess
import sys
import threading
import time

import numpy as np

import ameoba

ROOT = pathlib.Path(__file__).resolve().parents[1]
BIN = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release" / "ameoba"
SCENE = ROOT / "scenes" / "prototype-turn-half-pi.toml"


def best_of(n, f):
    times = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def scene_run_vs_cli(duration_s=200.0, repeats=5):
    sets = ["--set", f"sim.duration_s={duration_s}", "--set", "sim.record_every=100"]
    cli = best_of(repeats, lambda: subprocess.run([str(BIN), "run", str(SCENE), "--json", *sets],
                                                  capture_output=True, check=False))
    scene = ameoba.Scene.load(SCENE).set("sim.duration_s", duration_s).set("sim.record_every", 100)
    py = best_of(repeats, scene.run)
    return cli, py


def python_threads(duration_s=100.0):
    """Four scenes one after another, then on two Python threads (the GIL released)."""
    from concurrent.futures import ThreadPoolExecutor
    scenes = [ameoba.Scene.load(SCENE).set("sim.duration_s", duration_s).set("sim.record_every", 100)
              .set("control.beta", f"{b}pi") for b in (0.4, 0.5, 0.6, 0.7)]
    t = time.perf_counter()
    for sc in scenes:
        sc.run()
    one = time.perf_counter() - t
    t = time.perf_counter()
    with ThreadPoolExecutor(max_workers=2) as pool:
        list(pool.map(lambda sc: sc.run(), scenes))
    two = time.perf_counter() - t
    return one, two


def env_rate(env, seconds):
    from gymnasium.utils.performance import benchmark_step
    return benchmark_step(env, target_duration=seconds, seed=0)


def vector_rate(num_envs, threads, seconds):
    import gymnasium
    import ameoba.gym  # noqa: F401
    envs = gymnasium.make_vec("ameoba.gym:Corridor-v0", num_envs=num_envs,
                              vectorization_mode="vector_entry_point", threads=threads)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = [rng.uniform(-1, 1, (num_envs, 3)).astype(np.float32) for _ in range(64)]
    steps = 0
    t = time.perf_counter()
    while time.perf_counter() - t < seconds:
        envs.step(actions[(steps // num_envs) % 64])
        steps += num_envs
    rate = steps / (time.perf_counter() - t)
    envs.close()
    return rate


RSS = """
import gymnasium, numpy as np, ameoba.gym
envs = gymnasium.make_vec("ameoba.gym:Corridor-v0", num_envs=64, vectorization_mode="vector_entry_point")
envs.reset(seed=0)
rng = np.random.default_rng(0)
for _ in range(500):
    envs.step(rng.uniform(-1, 1, (64, 3)).astype(np.float32))
for line in open("/proc/self/status"):
    if line.startswith(("VmRSS", "VmHWM")):
        print(line.split()[1])
"""


def rss_64():
    out = subprocess.run([sys.executable, "-c", RSS], capture_output=True, text=True, check=True).stdout.split()
    return int(out[0]) / 1024, int(out[1]) / 1024  # peak, now (MB)


def interrupt_latency():
    scene = ameoba.Scene.load(SCENE).set("sim.duration_s", 20000).set("sim.record_every", 1000)
    sent = []
    timer = threading.Timer(0.3, lambda: (sent.append(time.perf_counter()), os.kill(os.getpid(), signal.SIGINT)))
    timer.start()
    try:
        scene.run()
    except KeyboardInterrupt:
        pass
    stopped = time.perf_counter()
    timer.join()
    return stopped - sent[0]


MARK, END = "<!-- bench -->", "<!-- /bench -->"


def render_table(meta):
    """The measurements as the markdown table docs/PYTHON.md holds between its markers."""
    out = [f"Measured by `{meta['command']}` on {meta['machine']}, {meta['date']}:", "",
           "| measure | value | against |", "|---|---|---|"]
    out += [f"| {r['measure']} | {r['value']} | {r['note']} |" for r in meta["rows"]]
    return "\n".join(out)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=5.0, help="per stepping measurement")
    p.add_argument("--json", help="also write the table here")
    p.add_argument("--doc", help="also write it into this markdown file, between its markers")
    args = p.parse_args()
    import gymnasium
    import ameoba.gym  # noqa: F401

    cli, py = scene_run_vs_cli()
    seq, par = python_threads()
    walker = env_rate(gymnasium.make("BipedalWalker-v3"), args.seconds)
    single = env_rate(gymnasium.make("ameoba.gym:Corridor-v0"), args.seconds)
    vec1 = vector_rate(64, 1, args.seconds)
    vec2 = vector_rate(64, 2, args.seconds)
    peak, now = rss_64()
    stop = interrupt_latency()
    def goal(text, ok):
        return f"{text}: {'met' if ok else 'not met'}"

    rows = [
        ("ameoba run, 40000 steps (wall, best of 5)", f"{cli * 1e3:.1f} ms", ""),
        ("Scene.run(), same scene", f"{py * 1e3:.1f} ms",
         goal(f"{py / cli:.3f}x the CLI (goal <= 1.05)", py / cli <= 1.05)),
        ("4 scenes on 2 Python threads (against one after another)", f"{par * 1e3:.0f} ms",
         f"{seq / par:.2f}x faster than {seq * 1e3:.0f} ms"),
        ("BipedalWalker-v3, single env", f"{walker:,.0f} steps/s", "reference"),
        ("Corridor-v0, single env", f"{single:,.0f} steps/s",
         goal(f"{single / walker:.2f}x BipedalWalker (goal >= 2)", single / walker >= 2)),
        ("Corridor-v0 vector, 64 envs, 1 thread", f"{vec1:,.0f} steps/s", f"{vec1 / walker:.2f}x BipedalWalker"),
        ("Corridor-v0 vector, 64 envs, 2 threads", f"{vec2:,.0f} steps/s",
         goal(f"{vec2 / walker:.2f}x BipedalWalker (goal >= 10)", vec2 / walker >= 10) + "; "
         + goal(f"{vec2 / vec1:.2f}x 1 thread (goal >= 1.6)", vec2 / vec1 >= 1.6)),
        ("64-env vector env process, peak RSS", f"{peak:.0f} MB", goal("goal < 200 MB", peak < 200)),
        ("Ctrl-C to KeyboardInterrupt in Scene.run()", f"{stop * 1e3:.0f} ms", goal("goal < 500 ms", stop < 0.5)),
    ]
    machine = f"{platform.machine()} {platform.system()}, {os.cpu_count()} cores, Python {platform.python_version()}"
    print(f"ameoba {ameoba.__version__} on {machine}, {time.strftime('%Y-%m-%d')}")
    w = max(len(r[0]) for r in rows)
    for name, value, note in rows:
        print(f"{name:{w}}  {value:>16}  {note}")
    meta = {"command": "python benches/python.py", "machine": machine, "date": time.strftime("%Y-%m-%d"),
            "rows": [{"measure": a, "value": b, "note": c} for a, b, c in rows]}
    if args.json:
        with open(args.json, "w") as f:
            json.dump(meta, f, indent=2)
            f.write("\n")
    if args.doc:
        text = open(args.doc, encoding="utf-8").read()
        a, b = text.index(MARK) + len(MARK), text.index(END)
        with open(args.doc, "w", encoding="utf-8") as f:
            f.write(text[:a] + "\n" + render_table(meta) + "\n" + text[b:])


if __name__ == "__main__":
    main()
