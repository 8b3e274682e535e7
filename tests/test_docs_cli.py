"""Every subcommand's --help ends with examples, and every example parses."""

from __future__ import annotations

import argparse
import shlex

import pytest

from terrell.cli import _parser


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    sub = next(a for a in _parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def _examples(parser: argparse.ArgumentParser) -> list[list[str]]:
    lines = (parser.epilog or "").splitlines()
    assert "examples:" in lines, f"{parser.prog}: no examples in --help"
    out = []
    for line in lines[lines.index("examples:") + 1 :]:
        if not line.startswith("  terrell "):
            break
        words = shlex.split(line.split("  #")[0], comments=True)
        if "COMMAND" not in words:
            out.append(words[1:])
    return out


@pytest.mark.parametrize("name", ["terrell", *_subcommands()])
def test_help_has_examples_that_parse(name):
    parser = _parser() if name == "terrell" else _subcommands()[name]
    examples = _examples(parser)
    assert examples, f"{name}: no runnable example"
    for argv in examples:
        if argv[-1:] == [">"] or ">" in argv:
            argv = argv[: argv.index(">")]
        if name != "terrell":
            assert argv[0] == name, f"{name}: example {argv} runs another command"
        _parser().parse_args(argv)  # exits (SystemExit) on a bad example
    assert "examples:" in parser.format_help()


def test_version():
    with pytest.raises(SystemExit) as exc:
        _parser().parse_args(["--version"])
    assert exc.value.code == 0
