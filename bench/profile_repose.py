"""Where a full-scale heap's time goes (issue 15): PyBullet's own profile timings, phase by phase.

Runs one repose test at the default setup (1000 twelve-sphere beans, 36 mm tube, 20 mm/s) with
``startStateLogging(STATE_LOGGING_PROFILE_TIMINGS)`` switched on for windows of WINDOW steps in each phase
(the falling fill, the packed column before the lift, early and late lift, the settle), and the wall time of
every step measured around ``World.step``. Writes the Chrome traces (open in chrome://tracing or Perfetto) and
prints per window: ms a step in total, in ``stepSimulation`` and its main children (Bullet's names), and
outside it (Python: the effects loop, the state checks, the tube's drive).

Usage: python -m bench.profile_repose [--seed 0] [--out DIR] [--window 10]
"""
import argparse
import json
import re
import time
from collections import defaultdict
from pathlib import Path

from beans import ContactPair, ContactParams
from rigs import ReposeRig
from rigs.world import World

PARAMS = ContactParams(ContactPair(0.39, 0.45, 0.095), ContactPair(0.4826, 0.449, 0.0715))
# Step numbers (1 ms steps) where a window opens: fill at 0 (beans falling) and 500 (packing), lift at 700
# and 2000 (the tube 40 mm and 26 mm... up), settle from the first step after the lift (found at run time).
WINDOWS = {"fill, falling (steps 0-)": 0, "fill, packed (steps 500-)": 500, "lift, early (steps 700-)": 700,
           "lift, late (steps 2000-)": 2000}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="/tmp/profile-repose")
    ap.add_argument("--window", type=int, default=10)
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    state = {"n": 0, "log": None, "label": None, "t_steps": defaultdict(list), "settle_at": None}
    original_step = World.step

    def step(world):
        n = state["n"]
        for label, start in WINDOWS.items():
            if n == start:
                _open(world, label)
        if state["settle_at"] is not None and n == state["settle_at"]:
            _open(world, "settle (first steps)")
        t0 = time.perf_counter()
        original_step(world)
        if state["label"] is not None:
            state["t_steps"][state["label"]].append(time.perf_counter() - t0)
            if len(state["t_steps"][state["label"]]) >= args.window:
                world.client.stopStateLogging(state["log"])
                state["log"], state["label"] = None, None
        state["n"] += 1

    def _open(world, label):
        path = out / (label.split(",")[0].split(" ")[0] + f"_{WINDOWS.get(label, 'settle')}.json")
        state["log"] = world.client.startStateLogging(world.client.STATE_LOGGING_PROFILE_TIMINGS, str(path))
        state["label"], state.setdefault("paths", {})[label] = label, path

    World.step = step
    rig = ReposeRig()
    original_park = None
    from rigs.tube import Tube
    original_park = Tube.park

    def park(tube):
        state["settle_at"] = state["n"] + 5
        return original_park(tube)
    Tube.park = park
    t0 = time.perf_counter()
    obs = rig.run(PARAMS, seed=args.seed)
    total = time.perf_counter() - t0
    print(json.dumps({"status": obs.status, "reason": obs.reason, "repose_deg": obs.values.get("repose_deg"),
                      "phases": obs.metadata.get("phases"), "wall_s": round(total, 1), "steps": state["n"]}))
    for label, path in state.get("paths", {}).items():
        path = next(path.parent.glob(path.name + "_*.json"))    # PyBullet appends _<n>.json to the name given
        wall_ms = 1e3 * sum(state["t_steps"][label]) / max(len(state["t_steps"][label]), 1)
        print(json.dumps({"window": label, "python_step_ms": round(wall_ms, 2), **summarise(path, len(state["t_steps"][label]))}))


EVENT = re.compile(r'"tid":(\d+),"ts":([\d.]+) ,"ph":"([BE])","name":"(.*?)"')


def summarise(path: Path, steps: int) -> dict:
    """ms a step in each of Bullet's timers: inclusive (with the timers inside it) and exclusive (its own),
    the 12 largest of each. The trace has begin/end events a line each, named with a running counter appended
    (stripped here); it is read line by line (a 1000-bean step writes ~5 MB)."""
    intervals = defaultdict(list)  # tid -> [(start_us, end_us, name)]
    opened = {}
    with open(path) as fh:
        for line in fh:
            m = EVENT.search(line)
            if not m:
                continue
            tid, ts, ph, name = m.group(1), float(m.group(2)), m.group(3), re.sub(r"\d+$", "", m.group(4))
            if ph == "B":
                opened[(tid, m.group(4))] = ts      # a B and its E share the counter-suffixed name
            elif (tid, m.group(4)) in opened:
                intervals[tid].append((opened.pop((tid, m.group(4))), ts, name))
    # Bullet writes a timer's begin and end when it ends, so children come before their parent in the file:
    # nest by time instead (sorted by start, the longer first; a timer is inside the last one still open).
    inclusive, exclusive = defaultdict(float), defaultdict(float)
    for spans in intervals.values():
        spans.sort(key=lambda t: (t[0], -t[1]))
        stack = []                  # [end, name, index into own]
        own = []
        for start, end, name in spans:
            while stack and stack[-1][0] <= start:
                stack.pop()
            dur = end - start
            own.append([name, dur])
            if stack:
                own[stack[-1][2]][1] -= dur
            stack.append((end, name, len(own) - 1))
            inclusive[name] += dur
        for name, mine in own:
            exclusive[name] += max(mine, 0.0)
    per = max(steps, 1) * 1e3       # us -> ms a step

    def top(d):
        return {k: round(v / per, 3) for k, v in sorted(d.items(), key=lambda kv: -kv[1])[:12]}
    return {"inclusive_ms_per_step": top(inclusive), "exclusive_ms_per_step": top(exclusive)}


if __name__ == "__main__":
    main()
