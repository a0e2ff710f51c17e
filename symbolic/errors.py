"""The one error type for bad user input.

``InputError`` names the argument and the rule it breaks; the CLI and the scene runner turn it into
one line and exit status 2. It lives in its own sympy-free module so that every layer can raise it.
"""


class InputError(ValueError):
    """A user-supplied value breaks a rule: ``argument`` names it, ``rule`` states the rule."""

    def __init__(self, argument: str, rule: str):
        self.argument = argument
        self.rule = rule
        super().__init__(f"{argument}: {rule}")
