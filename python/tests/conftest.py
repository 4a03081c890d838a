"""Shared paths: the repository and the command line of the same build."""

import os
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[2]
# pip builds release into the same target directory as `cargo build --release`.
BIN = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release" / "ameoba"
