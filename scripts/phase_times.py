#!/usr/bin/env python3
"""Where a run's time goes: the simulated seconds in each phase of the method (from one phase
event to the next, the last until the run's end; `start` is the time before the first, the
wrist's noise at rest), for one run (`blindgrasp run --json`) or, as the mean per run of each
experiment and method, for a campaign's records.

    blindgrasp run --method map --json > run.json && python3 scripts/phase_times.py run.json
    python3 scripts/phase_times.py results/map/runs.jsonl.gz
"""

import collections
import gzip
import json
import sys


def results(path):
    """Each run's (experiment, result): a campaign's records, or one run's JSON."""
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rt") as text:
        content = text.read()
    if path.endswith(".json"):
        result = json.loads(content)
        yield f"run ({result['method']})", result
        return
    for line in content.splitlines():
        record = json.loads(line)
        yield f"{record['experiment']} ({record['method']})", record["result"]


def phase_seconds(result):
    """Seconds per phase, in the order the phases first came."""
    seconds = collections.OrderedDict()
    phase, since = "start", 0.0
    for timed in result["timeline"]:
        if timed["event"] != "phase":
            continue
        seconds[phase] = seconds.get(phase, 0.0) + timed["time_s"] - since
        phase, since = timed["phase"], timed["time_s"]
    seconds[phase] = seconds.get(phase, 0.0) + result["sim_time_s"] - since
    # The run ends at its last phase's start: nothing is spent there.
    seconds.pop("done", None)
    return seconds


def main(path):
    totals = collections.defaultdict(lambda: collections.defaultdict(float))
    runs = collections.Counter()
    for experiment, result in results(path):
        runs[experiment] += 1
        for phase, seconds in phase_seconds(result).items():
            totals[experiment][phase] += seconds
    phases = []
    for experiment in totals:
        phases += [p for p in totals[experiment] if p not in phases]
    print("| experiment (method) | runs | " + " | ".join(phases) + " |")
    print("|---|---|" + "---|" * len(phases))
    for experiment, by_phase in totals.items():
        n = runs[experiment]
        cells = [f"{by_phase[p] / n:.1f} s" if p in by_phase else "–" for p in phases]
        print(f"| {experiment} | {n} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: phase_times.py RUN.json | RUNS.jsonl[.gz]")
    main(sys.argv[1])
