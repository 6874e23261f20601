"""The ``g4g`` command line: one module per subcommand, each adding itself through ``register``.

Wherever ``--json`` is given, stdout carries exactly one JSON document; progress and logs go
to stderr. Bad input exits with status 2 and a one-line message naming the file, key or value.
An :class:`~g4g_torch.objects.ObjectWarning` (an open mesh, a tiny object) is written to stderr
once per message, as ``g4g: warning: ...``.
"""
from __future__ import annotations

import argparse
import importlib
import logging
import sys
import warnings
from typing import List, Optional

#: the subcommands' modules, in the order of the help
_SUBCOMMANDS: List[str] = ["grasp", "generate", "eval", "viz", "bench", "robots", "objects"]


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="g4g", description="Dexterous grasp synthesis as a two-player game.")
    p.add_argument("-v", "--verbose", action="store_true", help="log more to stderr")
    sub = p.add_subparsers(dest="command")
    for mod in _SUBCOMMANDS:
        importlib.import_module(f"g4g_torch.cli.{mod}").register(sub)
    return p


def main(argv: Optional[List[str]] = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO, stream=sys.stderr,
                        format="%(message)s")
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    from g4g_torch.hand.config import ConfigError
    from g4g_torch.hand.kinematics import ModelError

    errors = [ConfigError, ModelError, FileNotFoundError, ValueError]
    try:
        from g4g_torch.objects import ObjectError

        errors.append(ObjectError)
    except Exception:  # pragma: no cover - objects module missing its dependencies
        pass
    try:
        with warnings.catch_warnings():  # restored on return: main() may run inside a caller's process
            _show_object_warnings()
            return int(args.func(args) or 0)
    except tuple(errors) as exc:
        if args.verbose:
            raise
        sys.stderr.write(f"g4g: error: {exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("g4g: interrupted\n")
        return 130


def _show_object_warnings() -> None:
    """ObjectWarnings to stderr as one ``g4g: warning: ...`` line each, every message once."""
    try:
        from g4g_torch.objects import ObjectWarning
    except Exception:  # pragma: no cover - objects module missing its dependencies
        return
    warnings.simplefilter("default", ObjectWarning)  # once per message and place (an object is loaded once)
    show = warnings.showwarning

    def showwarning(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, ObjectWarning):
            sys.stderr.write(f"g4g: warning: {message}\n")
        else:
            show(message, category, filename, lineno, file, line)

    warnings.showwarning = showwarning


if __name__ == "__main__":
    sys.exit(main())
