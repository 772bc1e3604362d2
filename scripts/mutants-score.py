#!/usr/bin/env python3
"""The score of one or more cargo-mutants runs of the core, per file and in all.

    python3 scripts/mutants-score.py mutants.out [other/mutants.out ...] [--save FILE]

Reads each run's outcomes.json, or a file of outcomes saved by --save (a mutant tested in
several runs counts once, with the outcome of the last run given), and
scripts/mutants-equivalent.txt, and prints, per file:
mutants tested, caught, timed out (counted as caught: the tests did not pass), unviable (did
not build), missed and listed as equivalent, and missed but not listed, which are the gaps.
The score is (caught + timeouts) / (caught + timeouts + gaps). Exits with status 1 when a
mutant listed as equivalent was caught (the list is then wrong about it).

--save FILE writes the merged outcomes, one mutant a line ("outcome<TAB>name", sorted), so
that they can be committed and counted again without the runs' directories:
scripts/mutants-outcomes.tsv is that file for the runs the README counts.
"""

import argparse
import json
import pathlib
import sys
from collections import Counter, defaultdict

HERE = pathlib.Path(__file__).resolve().parent


def equivalents() -> set[str]:
    names = set()
    for line in (HERE / "mutants-equivalent.txt").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            names.add(line.split(" # ")[0].strip())
    return names


def outcomes(dirs: list[str]) -> dict[str, str]:
    last: dict[str, str] = {}
    for d in dirs:
        if pathlib.Path(d).is_file():
            for line in pathlib.Path(d).read_text().splitlines():
                summary, name = line.split("\t", 1)
                last[name] = summary
            continue
        path = pathlib.Path(d) / "outcomes.json"
        for o in json.loads(path.read_text())["outcomes"]:
            scenario = o["scenario"]
            if not isinstance(scenario, dict) or "Mutant" not in scenario:
                continue  # the baseline
            m = scenario["Mutant"]
            name = m.get("name") or f'{m["source_file"]}: {m["description"]}'
            last[name] = o["summary"]
    return last


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", help="mutants.out directories or saved outcome files")
    parser.add_argument("--save", metavar="FILE", help="write the merged outcomes to FILE")
    args = parser.parse_args()
    eq = equivalents()
    got = outcomes(args.runs)
    if args.save:
        pathlib.Path(args.save).write_text("".join(f"{got[n]}\t{n}\n" for n in sorted(got)))
    table: dict[str, Counter] = defaultdict(Counter)
    gaps, wrong = [], []
    for name, summary in sorted(got.items()):
        f = name.split(":")[0]
        t = table[f]
        t["tested"] += 1
        if summary == "CaughtMutant":
            t["caught"] += 1
            if name in eq:
                wrong.append(name)
        elif summary == "Timeout":
            t["timeout"] += 1
        elif summary == "Unviable":
            t["unviable"] += 1
        elif summary == "MissedMutant":
            if name in eq:
                t["equivalent"] += 1
            else:
                t["gaps"] += 1
                gaps.append(name)
        else:
            t[summary] += 1
    cols = ["tested", "caught", "timeout", "unviable", "equivalent", "gaps"]
    print(f'{"file":44}' + "".join(f"{c:>11}" for c in cols) + f'{"score":>9}')
    total: Counter = Counter()
    for f in sorted(table):
        total.update(table[f])
    for f, t in [*sorted(table.items()), ("all", total)]:
        judged = t["caught"] + t["timeout"] + t["gaps"]
        score = f"{100 * (t['caught'] + t['timeout']) / judged:.1f} %" if judged else "-"
        print(f"{f:44}" + "".join(f"{t[c]:>11}" for c in cols) + f"{score:>9}")
    for g in gaps:
        print("gap:", g)
    for w in wrong:
        print("listed as equivalent but caught:", w)
    return 1 if wrong else 0


if __name__ == "__main__":
    sys.exit(main())
