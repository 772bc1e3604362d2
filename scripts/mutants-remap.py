#!/usr/bin/env python3
"""Carry the saved mutant outcomes and the list of equivalent mutants over an edit of the source.

    python3 scripts/mutants-remap.py REV

cargo-mutants names a mutant by its file, line and column ("src/x.rs:120:17: replace + with -
in f"). When a file of the core changes after a run, the mutants of its unchanged lines keep
their outcome but move to other lines. For each file named in scripts/mutants-outcomes.tsv or
scripts/mutants-equivalent.txt that differs between git revision REV and the working tree,
this matches the lines of the two versions (difflib) and renames every mutant whose line is
unchanged to its new line. A saved outcome on a line that changed or went is dropped (its
mutant must be run again) and listed; an equivalent mutant on such a line is listed and left
as it was, to be reviewed by hand (the script then exits with status 1).
"""

import argparse
import difflib
import pathlib
import re
import subprocess
import sys

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
NAME = re.compile(r"^(?P<file>[^:\s]+\.rs):(?P<line>\d+):(?P<col>\d+):")


def line_map(rev: str, file: str) -> dict[int, int] | None:
    """Old line number -> new line number for the unchanged lines (1-based); None if the
    file is the same in both."""
    old = subprocess.run(["git", "show", f"{rev}:{file}"], cwd=ROOT, check=True, capture_output=True, text=True).stdout
    new = (ROOT / file).read_text()
    if old == new:
        return None
    a, b = old.splitlines(), new.splitlines()
    mapping: dict[int, int] = {}
    for block in difflib.SequenceMatcher(a=a, b=b, autojunk=False).get_matching_blocks():
        for k in range(block.size):
            mapping[block.a + k + 1] = block.b + k + 1
    return mapping


def rename(name: str, maps: dict[str, dict[int, int] | None]) -> str | None:
    """The mutant's name at its new line; the name itself if its file did not change; None if
    its line changed."""
    m = NAME.match(name)
    if not m or m["file"] not in maps or maps[m["file"]] is None:
        return name
    new = maps[m["file"]].get(int(m["line"]))
    if new is None:
        return None
    return f'{m["file"]}:{new}:{m["col"]}:' + name[m.end() :]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("rev", help="the git revision the saved names refer to")
    args = parser.parse_args()
    tsv, eq = HERE / "mutants-outcomes.tsv", HERE / "mutants-equivalent.txt"
    tsv_lines, eq_lines = tsv.read_text().splitlines(), eq.read_text().splitlines()
    files = {m["file"] for line in tsv_lines for m in [NAME.match(line.split("\t", 1)[-1])] if m}
    files |= {m["file"] for line in eq_lines for m in [NAME.match(line)] if m}
    maps = {f: line_map(args.rev, f) for f in sorted(files)}
    kept, dropped = [], []
    for line in tsv_lines:
        summary, name = line.split("\t", 1)
        new = rename(name, maps)
        if new is None:
            dropped.append(name)
        else:
            kept.append(f"{summary}\t{new}")
    tsv.write_text("".join(f"{k}\n" for k in sorted(kept, key=lambda k: k.split("\t", 1)[1])))
    review, out = [], []
    for line in eq_lines:
        if line.strip() and not line.startswith("#"):
            name, sep, why = line.partition(" # ")
            new = rename(name.strip(), maps)
            if new is None:
                review.append(name.strip())
            else:
                line = new + (" " + sep + why if sep else "")
                line = line.replace("  # ", " # ")
        out.append(line)
    eq.write_text("".join(f"{o}\n" for o in out))
    changed = [f for f, m in maps.items() if m is not None]
    print(f"files changed since {args.rev}: {', '.join(changed) or 'none'}")
    print(f"saved outcomes kept: {len(kept)}; dropped (their lines changed, run them again): {len(dropped)}")
    for d in dropped:
        print(f"  {d}")
    if review:
        print(f"equivalent mutants on changed lines, left as they were (review them): {len(review)}")
        for r in review:
            print(f"  {r}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
