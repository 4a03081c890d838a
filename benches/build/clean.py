"""A clean release build of ameoba, timed: `cargo build --release --locked` into an empty
target directory (the registry's sources already downloaded), its wall time, the number of
compilation units cargo reports and the size of the binary, kept as entry `clean_build`
of a figures file (docs/data/timings.json) with the command, the machine and the date.

    python3 benches/build/clean.py --json docs/data/timings.json

It takes as long as the build (about 12 minutes on 2 cores): run it on a quiet machine.
"""

import argparse
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benches"))
from figures import keep  # noqa: E402  (the same entries as ameoba's figures)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", type=pathlib.Path, required=True, help="the figures file to keep the entry in")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="ameoba-clean-build-") as target:
        env = dict(os.environ, CARGO_TARGET_DIR=target, CARGO_TERM_COLOR="never")
        t = time.monotonic()
        out = subprocess.run(["cargo", "build", "--release", "--locked"], cwd=ROOT, env=env,
                             capture_output=True, text=True)
        wall = time.monotonic() - t
        if out.returncode != 0:
            sys.exit(f"clean.py: the build failed:\n{out.stderr[-4000:]}")
        units = len(re.findall(r"^\s*Compiling ", out.stderr, re.M))
        size = (pathlib.Path(target) / "release" / "ameoba").stat().st_size
    rustc = subprocess.run(["rustc", "--version"], capture_output=True, text=True).stdout.strip()
    entry = {
        "wall_s": wall,
        "wall_min": wall / 60.0,
        "crates_compiled": units,
        "binary_mb": size / 1e6,
        "rustc": rustc,
    }
    path = args.json if args.json.is_absolute() else pathlib.Path.cwd() / args.json
    keep(path, "clean_build", f"python3 benches/build/clean.py --json {args.json}", entry)
    print(f"clean build {wall / 60:.1f} min, {units} crates compiled, binary {size / 1e6:.1f} MB -> {path} `clean_build`")


if __name__ == "__main__":
    main()
