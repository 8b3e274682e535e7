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
from terrell.cli import add_bench_arguments, run_bench  # noqa: E402
from terrell.errors import TerrellError  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=" ".join(__doc__.split("\n")[:2]))
    add_bench_arguments(ap)  # the options of terrell bench
    ap.add_argument("--save-json", type=Path, help="also write the JSON document to this file")
    ap.add_argument("--markdown", type=Path, help="re-print the tables of a saved JSON run")
    args = ap.parse_args(argv)
    if args.markdown is not None:
        doc = json.loads(args.markdown.read_text(encoding="utf-8"))
        sys.stdout.write(bench.markdown_from_document(doc))
        return 0
    try:
        return run_bench(args, save_json=args.save_json)
    except TerrellError as exc:
        print(f"bench_tables.py: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
