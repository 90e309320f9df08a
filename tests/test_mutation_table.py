"""``scripts/mutation_table.py``: the docs/TESTING.md table from mutmut's result files, with
the survivors judged equivalent counted apart (a made-up run of two modules, counted by hand)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "mutation_table.py"

JUDGED = """
### Survivors, judged

- `pkg.core`, E: dtype dropped: `x_f__mutmut_2`, `_3`, `x_g__mutmut_1`
- `pkg.core`, E, judged one by one: `x_h__mutmut_9` (a tie); `x_h__mutmut_8` (a tie)
- `pkg.gone`, E: `x_old__mutmut_1`

OPEN, by module:

- `pkg.core` (1): `x_f__mutmut_4`
"""


@pytest.fixture
def table():
    spec = importlib.util.spec_from_file_location("mutation_table", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _meta(root: Path, module: str, codes: dict[str, int | None]) -> None:
    path = root / "mutants" / (module.replace(".", "/") + ".py.meta")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"exit_code_by_key": codes}))


def test_judged_names_expand_the_short_forms(table) -> None:
    assert table.judged_equivalent(JUDGED) == {
        "pkg.core.x_f__mutmut_2",
        "pkg.core.x_f__mutmut_3",
        "pkg.core.x_g__mutmut_1",
        "pkg.core.x_h__mutmut_8",
        "pkg.core.x_h__mutmut_9",
        "pkg.gone.x_old__mutmut_1",
    }  # the OPEN list is not


def test_rows_count_equivalent_survivors_apart(table, tmp_path, monkeypatch, capsys) -> None:
    core = {f"pkg.core.x_f__mutmut_{i}": 1 for i in range(5, 12)}  # 7 killed
    core |= {
        "pkg.core.x_f__mutmut_2": 0,  # survived, judged E
        "pkg.core.x_f__mutmut_3": 0,  # survived, judged E
        "pkg.core.x_f__mutmut_4": 0,  # survived, open
        "pkg.core.x_g__mutmut_1": 1,  # judged E but killed in this run: stale
        "pkg.core.x_z__mutmut_1": 33,  # no tests
        "pkg.core.x_z__mutmut_2": None,  # not run
        "pkg.core.x_h__mutmut_8": None,  # not run
        "pkg.core.x_z__mutmut_3": 24,  # timeout: killed
    }
    _meta(tmp_path, "pkg.core", core)
    _meta(tmp_path, "pkg.other", {"pkg.other.x_a__mutmut_1": 1, "pkg.other.x_a__mutmut_2": 0})
    (tmp_path / "TESTING.md").write_text(JUDGED)
    monkeypatch.chdir(tmp_path)
    assert table.main(["--judged", "TESTING.md"]) == 0
    out, err = capsys.readouterr()
    rows = {line.split(" | ")[0]: line.split(" | ")[1:] for line in out.splitlines() if "`" in line}
    # mutants, not run, killed, survived, of them equivalent, no tests, other, %, % non-eq
    assert rows["| `pkg.core`"] == "15 | 2 | 9 | 3 | 2 | 1 | 0 | 75.0 | 90.0 |".split(" | ")
    assert rows["| `pkg.other`"] == "2 | 0 | 1 | 1 | 0 | 0 | 0 | 50.0 | 50.0 |".split(" | ")
    total = next(line for line in out.splitlines() if line.startswith("| **all**"))
    assert total == "| **all** | 17 | 2 | 10 | 4 | 2 | 1 | 0 | 71.4 | 83.3 |"
    open_list = [line for line in out.splitlines() if line.startswith("- ")]
    assert open_list == ["- `pkg.core.x_f__mutmut_4`", "- `pkg.other.x_a__mutmut_2`"]
    # judged names this run killed or does not have
    assert "pkg.core.x_g__mutmut_1" in err and "pkg.gone.x_old__mutmut_1" in err
    assert "pkg.core.x_h__mutmut_9" in err  # not in the run at all
    assert "x_f__mutmut_2" not in err
    assert "x_h__mutmut_8" not in err  # judged, not run here: not stale
