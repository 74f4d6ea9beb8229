"""The hand-written mutations of tests/mutation/mutations.toml still apply (issue 26): each
one's text ``old`` occurs exactly once in its ``file``, as run_mutations.py requires.  A
file split or an edit that moves the text makes the list stale; this says so at once,
instead of at the next (long) mutation run."""

from __future__ import annotations

from pathlib import Path

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]


def test_every_mutation_matches_exactly_once():
    muts = tomllib.loads((ROOT / "tests" / "mutation" / "mutations.toml").read_text())
    stale = []
    for m in muts["mutation"]:
        path = ROOT / m["file"]
        count = path.read_text().count(m["old"]) if path.is_file() else -1
        if count != 1:
            stale.append(f"{m['id']}: {m['file']} ({count} matches)")
    assert not stale, "stale mutations: " + "; ".join(stale)
