"""``python -m pdcouple`` and the ``pdcouple`` console script.

Everything is imported inside the ``try``, so an interrupt (SIGINT) during start-up ends with one
line and exit status 130, never a traceback.
"""
import sys


def entry() -> None:
    try:
        from .cli import main
        code = main()
    except KeyboardInterrupt:
        print("pdcouple: interrupted", file=sys.stderr)
        code = 130
    sys.exit(code)


if __name__ == "__main__":
    entry()
