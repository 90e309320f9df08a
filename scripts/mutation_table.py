"""Summarise a mutmut run: one Markdown row per mutated module (mutants, killed, survived).

Reads the ``mutants/**/*.py.meta`` files mutmut leaves behind and prints the table that
``docs/TESTING.md`` keeps, then the surviving mutants' names (``mutmut show NAME`` prints the
diff of one). Killed counts mutants a test failed on and timeouts (a mutant that makes the
tests hang is caught, too); mutants no test executes are counted apart ("no tests"), and so
are mutants generated but not run yet ("not run"). The kill rate is of the mutants run that
some test executes.

With ``--judged FILE`` (``docs/TESTING.md``) the survivors that file judges equivalent (the
mutant names in its "Survivors, judged" list before "OPEN, by module") are counted apart,
and the table adds the kill rate of the non-equivalent mutants; survivors it does not judge
are listed as open, and names it judges that this run killed or does not have (not the ones
it has not run yet) are printed as stale, so the file can be brought up to date.

Usage: ``python scripts/mutation_table.py [--judged FILE] [MODULE_GLOB ...]`` from the
repository root.
"""

from __future__ import annotations

import fnmatch
import json
import re
import sys
from pathlib import Path

KILLED = {1, 3, -24, 24, 36, 152, 255}
SURVIVED = {0}
NO_TESTS = {5, 33}
#: A judged mutant in the file: ``module`` in backticks opens an entry; ``x_f__mutmut_N`` names
#: a mutant of it, ``_N`` another mutant of the function named last.
_MODULE = re.compile(r"^- `([A-Za-z_][\w.]*)`")
_NAME = re.compile(r"`(x[^`\s]*__mutmut_\d+|_\d+)`")


def module_of(meta: Path) -> str:
    """``mutants/yanarm_core/body/clearance.py.meta`` -> ``yanarm_core.body.clearance``."""
    return ".".join(meta.relative_to("mutants").with_suffix("").with_suffix("").parts)


def judged_equivalent(text: str) -> set[str]:
    """The full mutant names the "Survivors, judged" list of ``text`` calls equivalent."""
    start = text.index("### Survivors, judged")
    section = text[start : text.index("OPEN, by module", start)]
    names: set[str] = set()
    for line in section.splitlines():
        module = _MODULE.match(line)
        if not module:
            continue
        last = ""
        for token in _NAME.findall(line):
            if token.startswith("_"):
                token = re.sub(r"__mutmut_\d+$", "__mutmut_" + token[1:], last)
            else:
                last = token
            names.add(f"{module.group(1)}.{token}")
    return names


def summarise(patterns: list[str], equivalent: set[str]) -> tuple[list[tuple], list[str], set]:
    """The table's rows, the open survivors, and the judged names that are not survivors."""
    rows, survivors, every_survivor, unrun = [], [], set(), set()
    for meta in sorted(Path("mutants").rglob("*.py.meta")):
        module = module_of(meta)
        codes = json.loads(meta.read_text())["exit_code_by_key"]
        if patterns:
            codes = {k: c for k, c in codes.items() if _matches(k, patterns)}
        checked = {k: c for k, c in codes.items() if c is not None}
        unrun.update(k for k, c in codes.items() if c is None)
        if not checked:
            continue
        killed = sum(c in KILLED for c in checked.values())
        survived = [k for k, c in checked.items() if c in SURVIVED]
        same = sum(k in equivalent for k in survived)
        no_tests = sum(c in NO_TESTS for c in checked.values())
        other = len(checked) - killed - len(survived) - no_tests
        not_run = len(codes) - len(checked)
        rows.append((module, len(codes), not_run, killed, len(survived), same, no_tests, other))
        survivors += [k for k in survived if k not in equivalent]
        every_survivor.update(survived)
    # judged names this run killed, or has no mutant of (not those it did not run yet)
    stale = {k for k in equivalent if _matches(k, patterns)} - every_survivor - unrun
    return rows, survivors, stale


def _matches(name: str, patterns: list[str]) -> bool:
    return not patterns or any(fnmatch.fnmatch(name, p) for p in patterns)


def _shares(killed: int, survived: int, same: int, other: int) -> tuple[str, str]:
    tested = killed + survived + other
    share = f"{100 * killed / tested:.1f}" if tested else "-"
    rest = tested - same
    return share, (f"{100 * killed / rest:.1f}" if rest else "-")


def main(argv: list[str]) -> int:
    equivalent: set[str] = set()
    if argv[:1] == ["--judged"]:
        equivalent = judged_equivalent(Path(argv[1]).read_text())
        argv = argv[2:]
    rows, survivors, stale = summarise(argv, equivalent)
    print(
        "| module | mutants | not run | killed | survived | of them equivalent | no tests "
        "| other | killed % | killed % of the non-equivalent |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    total = [0] * 7
    for row in rows:
        module, n, not_run, killed, survived, same, no_tests, other = row
        share, share_ne = _shares(killed, survived, same, other)
        cells = " | ".join(str(x) for x in row[1:])
        print(f"| `{module}` | {cells} | {share} | {share_ne} |")
        total = [t + x for t, x in zip(total, row[1:], strict=True)]
    n, not_run, killed, survived, same, no_tests, other = total
    share, share_ne = _shares(killed, survived, same, other)
    cells = " | ".join(str(x) for x in total)
    print(f"| **all** | {cells} | {share} | {share_ne} |")
    if survivors:
        print("\nOpen survivors, not judged equivalent (`mutmut show NAME`):")
        for name in survivors:
            print(f"- `{name}`")
    if stale and equivalent:
        print(f"\n{len(stale)} judged equivalent but killed or absent here:", file=sys.stderr)
        for name in sorted(stale):
            print(f"  {name}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
