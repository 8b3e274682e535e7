"""The paper's tables 1 and 2 beside the plain baseline, and table 3 (the retarded-time
budget): a thin wrapper of ``terrell bench``.

    .venv/bin/python benchmarks/bench_tables.py [--size 1280x720] [--quick] [--json]
        [--frames N] [--warmup N] [--table 1|2|3|all] [--samples 4] [--objects cube,train]
        [--save-json out.json]

prints the Markdown tables of docs/benchmarks.md (or, with ``--json``, the records);
``--save-json`` also writes the JSON document to a file, and ``--markdown FILE.json``
re-prints the tables of a saved run without rendering anything. See :mod:`terrell.bench`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from terrell import bench  # noqa: E402


def _size(text: str) -> tuple[int, int]:
    w, h = (int(v) for v in text.lower().split("x"))
    return w, h


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=" ".join(__doc__.split("\n")[:2]))
    ap.add_argument("--size", type=_size)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--frames", type=int)
    ap.add_argument("--warmup", type=int)
    ap.add_argument("--table", choices=("1", "2", "3", "all"), default="all")
    ap.add_argument("--samples", type=int, choices=(1, 2, 4, 8))
    ap.add_argument("--objects", type=lambda s: s.split(","))
    ap.add_argument("--save-json", type=Path)
    ap.add_argument("--markdown", type=Path, help="re-print the tables of a saved JSON run")
    args = ap.parse_args(argv)
    if args.markdown is not None:
        doc = json.loads(args.markdown.read_text(encoding="utf-8"))
        sys.stdout.write(bench.markdown_from_document(doc))
        return 0
    return bench.main(
        size=args.size,
        quick=args.quick,
        as_json=args.json,
        frames=args.frames,
        table=args.table,
        warmup=args.warmup,
        samples=args.samples,
        objects=args.objects,
        save_json=args.save_json,
    )


if __name__ == "__main__":
    raise SystemExit(main())
