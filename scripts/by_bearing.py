#!/usr/bin/env python3
"""Each object of a campaign's runs by its bearing from the base's axis (0° along +x, 90°
along +y, in 20° sectors) and how it ended: the first thing that went wrong with it, or
"placed". For tables beside the base (`experiment random --near-base`), where the arm's
reach, not the table, decides.

    python3 scripts/by_bearing.py results/near-base-map/runs.jsonl
"""

import collections
import gzip
import json
import math
import sys


def records(path):
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rt") as lines:
        for line in lines:
            yield json.loads(line)


def main(path):
    sectors = collections.defaultdict(collections.Counter)
    for record in records(path):
        for obj in record["result"]["objects"]:
            bearing = math.degrees(math.atan2(obj["y"], obj["x"]))
            problem = obj.get("problem")
            how = problem["cause"] if problem else obj["outcome"]
            sectors[int(bearing // 20) * 20][how] += 1
    print("| bearing | objects | how they ended |")
    print("|---|---|---|")
    for start in sorted(sectors):
        counts = sectors[start]
        ended = ", ".join(f"{how} {n}" for how, n in counts.most_common())
        print(f"| {start}° to {start + 20}° | {sum(counts.values())} | {ended} |")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: by_bearing.py RUNS.jsonl[.gz]")
    main(sys.argv[1])
