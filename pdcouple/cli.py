"""The ``pdcouple`` command line: solve, run, adapt, codegen, vmax, taylor, dispersion, reflect.

Bad input ends with one line ``pdcouple: error: ARGUMENT: RULE`` on stderr and exit status 2;
errors raised by the core name a model field and are worded here as the flag
(:func:`pdcouple.vocabulary.worded`). Every command prints one JSON object (JSON Lines where it
prints several) with ``--json``. Start-up imports neither numpy, scipy nor sympy: each command
imports what it needs when it runs. Main entry point: :func:`main`.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

from pdcouple.symbolic.errors import InputError

from .options import SOLVE_OPTIONS
from .vocabulary import worded


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise InputError(self.prog, message)


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("pdcouple")
    except PackageNotFoundError:
        return "unknown"


def _parser() -> argparse.ArgumentParser:
    from .symbolic_cli import add_taylor_arguments, add_vmax_arguments
    parser = _Parser(prog="pdcouple", description="Verify local–nonlocal coupling methods on a 1D bar.")
    parser.add_argument("--version", action="version", version=f"pdcouple {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    solve = sub.add_parser("solve", help="solve coupled systems and report Δ_max (eqs. 65–67)")
    for opt in SOLVE_OPTIONS:
        solve.add_argument(opt.flag, dest=opt.field, default=None, help=f"{opt.help} (default {opt.default})",
                           action="append" if opt.repeat else "store")
    solve.add_argument("--json", action="store_true", help="print one JSON object per combination (JSON Lines; "
                                                           "default: a Markdown table)")

    run = sub.add_parser("run", help="run a scene file: only the outputs it asks for")
    run.add_argument("scene", help="scene file (TOML), see docs/scenes.md")
    run.add_argument("--json", action="store_true", help="print one JSON object with results and `computed` "
                                                         "(default: Markdown tables)")
    run.add_argument("--out", default=None, help="directory for figures (PNG, PDF) and tables (Markdown, CSV) "
                                                 "(default: write nothing)")
    run.add_argument("--quiet", action="store_true", help="no progress bar; with --out, no tables on stdout "
                                                          "(default: a progress bar on a terminal)")

    from .adapt.cli import add_adapt_arguments
    add_adapt_arguments(sub.add_parser("adapt", help="place the nonlocal patches to a tolerance on the modeling error "
                                                     "against PD everywhere"))

    from .codegen_cli import add_codegen_arguments
    add_codegen_arguments(sub.add_parser("codegen", help="write, check or show the generated assembly modules"))
    add_vmax_arguments(sub.add_parser("vmax", help="closed-form modeling error v(x), v_max, x_max (section 3.2)"))
    add_taylor_arguments(sub.add_parser("taylor", help="Taylor expansion of an operator or stencil"))
    from .dynamics.cli import add_dispersion_arguments, add_reflect_arguments
    add_dispersion_arguments(sub.add_parser("dispersion", help="dispersion relations ω(θ), ω_max and the explicit "
                                                               "time-step limit"))
    add_reflect_arguments(sub.add_parser("reflect", help="reflection and transmission of a lattice wave at a patch"))
    return parser


def _numerical_failure(exc: BaseException) -> bool:
    """A singular or overflowing float system (e.g. E so small that it rounds to 0)."""
    import numpy as np
    return isinstance(exc, (np.linalg.LinAlgError, FloatingPointError, OverflowError, ZeroDivisionError))


def _command(args) -> int:
    if args.command == "solve":
        from .solve_cli import run_solve
        return run_solve(args)
    if args.command == "adapt":
        from .adapt.cli import run_adapt
        return run_adapt(args)
    if args.command == "codegen":
        from .codegen_cli import run_codegen
        return run_codegen(args)
    if args.command == "run":
        from .scene_cli import run_scene_command
        return run_scene_command(args)
    if args.command == "vmax":
        from .records import check_finite
        from .symbolic_cli import run_vmax
        result = check_finite(run_vmax(vars(args)))
        print(json.dumps(result, allow_nan=False) if args.json else "\n".join(f"{k}: {v}" for k, v in result.items()))
        return 0
    if args.command in ("dispersion", "reflect"):
        from .dynamics import cli as dynamics
        return dynamics.run_dispersion(args) if args.command == "dispersion" else dynamics.run_reflect(args)
    from .symbolic_cli import taylor_report
    report = taylor_report(vars(args))
    print(json.dumps(report) if args.json else report["text"])
    return 0


def _one_line_warning(message, category, filename, lineno, file=None, line=None) -> str:
    return f"pdcouple: warning: {message}\n"


def main(argv: list[str] | None = None) -> int:
    import warnings
    try:
        warnings.simplefilter("ignore", RuntimeWarning)   # non-finite values are refused, not warned about
        warnings.formatwarning = _one_line_warning
        args = _parser().parse_args(argv)
        return _command(args)
    except InputError as exc:
        print(f"pdcouple: error: {worded(exc, 'cli')}", file=sys.stderr)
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


if __name__ == "__main__":
    sys.exit(main())
