"""The figures file the documents quote (docs/data/timings.json), from Python: the same
machine string and the same entry layout as ameoba's `output::figures` (the command, the
machine and the date beside each entry's values)."""

import datetime
import json
import os
import pathlib
import platform


def machine():
    """This machine as ameoba's figures name it: `x86_64 Linux, 2 cores (CPU model)`."""
    cpu = ""
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = " (" + " ".join(line.split(":", 1)[1].split()) + ")"
                break
    except OSError:
        pass
    system = {"Linux": "Linux", "Darwin": "macOS", "Windows": "Windows"}.get(platform.system(), platform.system())
    return f"{platform.machine()} {system}, {os.cpu_count()} cores{cpu}"


def today():
    """Today's date (UTC), `YYYY-MM-DD`."""
    return datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")


def keep(path, name, command, values):
    """Sets entry `name` of the figures file `path` to `values` with the command, this
    machine and today beside them, keeping the other entries; written whole or not at all."""
    path = pathlib.Path(path)
    data = json.loads(path.read_text()) if path.exists() else {}
    data[name] = {"command": command, "machine": machine(), "date": today(), **values}
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")
    tmp.replace(path)
