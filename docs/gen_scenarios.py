"""Write docs/scenarios.md and scenarios/scenario.schema.json from the scenario models,
and sweeps/sweep.schema.json from the sweep file's.

    python docs/gen_scenarios.py          # rewrite both (atomically)
    python docs/gen_scenarios.py --check  # exit 1 if either is stale (what the test checks)

Both come from `cotransport.schema` (the pydantic models of `cotransport.scenario` and the
parameter table of configs/paper.yaml), with the built-in tasks and assigners only; the
sweep schema from `cotransport.sweep_schema` (the generator families, the same
parameters and assigners).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cotransport.schema import SCHEMA_FILE, builtin_schema, reference_markdown, schema_text
from cotransport.sweep_schema import SCHEMA_FILE as SWEEP_SCHEMA_FILE
from cotransport.sweep_schema import sweep_schema_text
from cotransport.trace import atomic_write_text

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "scenarios.md"
SCHEMA = ROOT / "scenarios" / SCHEMA_FILE
SWEEP_SCHEMA = ROOT / "sweeps" / SWEEP_SCHEMA_FILE


def outputs() -> dict[Path, str]:
    """Each generated file and the text it should hold."""
    schema = builtin_schema()
    return {SCHEMA: schema_text(schema), PAGE: reference_markdown(schema),
            SWEEP_SCHEMA: sweep_schema_text()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="only say whether they are stale")
    args = ap.parse_args(argv)
    stale = [p for p, text in outputs().items()
             if not p.is_file() or p.read_text(encoding="utf-8") != text]
    if args.check:
        for p in stale:
            print(f"{p.relative_to(ROOT)} is stale: run python docs/gen_scenarios.py")
        return 1 if stale else 0
    for p, text in outputs().items():
        atomic_write_text(p, text)
        print(f"wrote {p.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
