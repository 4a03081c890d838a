#!/usr/bin/env bash
# rrd-decode.sh FILE.rrd: the decoded content (every chunk, every row), record ids,
# chunk/row ids, start times and blueprint view UUIDs masked; chunks sorted so that the
# blueprint's random view order does not matter.
venv=${RRD_VIEW_VENV:-$HOME/.cache/rrd-view/venv-0.36.3}
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv" && "$venv/bin/pip" install -q "rerun-sdk==0.36.3"
fi
R=$(ls "$venv"/lib/python3*/site-packages/rerun_sdk/rerun_cli/rerun | head -n 1)
"$R" rrd print -vvv "$1" 2>/dev/null | python3 -c '
import re,sys
t=sys.stdin.read()
t=re.sub(r"rec_[0-9a-f]{32}","rec_ID",t)
t=re.sub(r"(chunk|row)_[0-9A-Fa-f]{32}",r"\1_ID",t)
t=re.sub(r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}","UUID",t)
t=re.sub(r"\[1[0-9]{18}\]","[START_TIME]",t)
t=re.sub(r"20[0-9]{2}-[0-9]{2}-[0-9]{2}T[0-9:.]+","LOG_TIME",t)
t=re.sub(r"/view/[0-9a-f-]+…","/view/UUID…",t)
t=re.sub(r" +│"," │",t); t=re.sub(r"─+","─",t)
blocks=re.split(r"\n(?=Chunk\(|StoreInfo)",t)
# The blueprint (layout) store has random view and container ids; its content is
# compared as the set of its entity paths, the recording store chunk by chunk.
bp=lambda b: re.search(r" - /(view|container|viewport|time_panel)\b", b.split("\n")[0]) or b.startswith("StoreInfo") or "BlueprintActivation" in b
print("\n".join(sorted(b for b in blocks if not bp(b))))
print("blueprint entities:", sorted(set(b.split("\n")[0].split(" - ")[1] for b in blocks if bp(b) and " - " in b.split("\n")[0])))
'
