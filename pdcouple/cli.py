"""The ``pdcouple`` command line: solve, run, codegen, vmax, taylor.

Bad input ends with one line ``pdcouple: error: ARGUMENT: RULE`` on stderr and exit status 2.
Main entry point: :func:`main`.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

from pdcouple.symbolic.errors import InputError

from .options import SOLVE_OPTIONS


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise InputError(self.prog, message)


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="pdcouple", description="Verify local–nonlocal coupling methods on a 1D bar.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    solve = sub.add_parser("solve", help="solve coupled systems and report Δ_max (eqs. 65–67)")
    for opt in SOLVE_OPTIONS:
        solve.add_argument(opt.name, default=opt.default, help=f"{opt.help} (default {opt.default})")
    solve.add_argument("--json", action="store_true", help="print one JSON object per combination (JSON Lines)")

    codegen = sub.add_parser("codegen", help="write, check or show the generated assembly modules")
    codegen.add_argument("action", nargs="?", choices=("write", "show"), default="write")
    codegen.add_argument("--check", action="store_true", help="exit 1 when a committed module is stale")
    codegen.add_argument("--method", default="MSCM")
    codegen.add_argument("--bc", default="mixed")
    codegen.add_argument("--m", default="2")
    codegen.add_argument("--variant", default="text")

    from .scene_cli import add_run_arguments
    from .vmax import add_taylor_arguments, add_vmax_arguments
    add_run_arguments(sub.add_parser("run", help="run a scene file: only the outputs it asks for"))
    add_vmax_arguments(sub.add_parser("vmax", help="closed-form modeling error v(x), v_max, x_max (section 3.2)"))
    add_taylor_arguments(sub.add_parser("taylor", help="Taylor expansion of an operator or stencil"))
    return parser


def _codegen(args) -> int:
    from pdcouple.symbolic import codegen
    from pdcouple.symbolic.numbers import parse_int
    if args.action == "show":
        m = parse_int(args.m, "--m", minimum=1, maximum=4096)
        print(codegen.generate(args.method, args.bc, m, args.variant), end="")
        return 0
    if args.check:
        problems = codegen.check_shipped()
        for line in problems:
            print(line)
        if problems:
            print(f"{len(problems)} generated module(s) out of date: run `pdcouple codegen`", file=sys.stderr)
            return 1
        print("generated modules are up to date")
        return 0
    written = codegen.write_shipped()
    print(f"wrote {len(written)} module(s) under {codegen.SHIPPED_DIR}")
    return 0


def _numerical_failure(exc: BaseException) -> bool:
    """A singular or overflowing float system (e.g. E so small that it rounds to 0)."""
    import numpy as np
    return isinstance(exc, (np.linalg.LinAlgError, FloatingPointError, OverflowError, ZeroDivisionError))


def main(argv: list[str] | None = None) -> int:
    try:
        args = _parser().parse_args(argv)
        if args.command == "solve":
            from .report import run_solve
            return run_solve(args)
        if args.command == "codegen":
            return _codegen(args)
        if args.command == "run":
            from .scene_cli import run_scene_command
            return run_scene_command(args)
        if args.command == "vmax":
            from .vmax import run_vmax
            result = run_vmax(vars(args))
            print(json.dumps(result) if args.json else "\n".join(f"{k}: {v}" for k, v in result.items()))
            return 0
        if args.command == "taylor":
            from .vmax import run_taylor
            print(run_taylor(vars(args)))
            return 0
    except InputError as exc:
        print(f"pdcouple: error: {exc}", file=sys.stderr)
        return 2
    except (ArithmeticError, ValueError) as exc:
        if not _numerical_failure(exc):
            raise
        print(f"pdcouple: error: the system could not be solved in this arithmetic ({exc}); "
              "check E, δ and the solution, or use --arithmetic exact or mpmath:50", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("pdcouple: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
