"""Fuzzed bad input: the CLI, expression strings and scene files.

Every input either succeeds (exit 0) or ends with exactly one line ``pdcouple: error: ARG: RULE``
on stderr and exit 2 — never a traceback. Grids stay small: the size guard is lowered through
``PDCOUPLE_MAX_UNKNOWNS`` so that a fuzzed δ cannot start a long solve, and m is drawn from values
whose kernels are shipped (m ≤ 8) or that the option table refuses (m > 4096): generating a kernel
for 8 < m ≤ 4096 is slow, not unsafe, and is covered by test_hard_cases.
Power towers of literals such as ``(((10**64)**64)**64)**64`` are refused by the parser's size
rule before sympy evaluates them (:func:`test_power_towers_are_refused_by_the_size_rule`). The
limit variables themselves are fuzzed too (:func:`test_limit_variables_never_traceback`): any
value is used or refused in one line. No test here measures time.
"""
from __future__ import annotations

import contextlib
import io
import traceback

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from pdcouple.cli import main
from pdcouple.symbolic.errors import InputError
from pdcouple.symbolic.expressions import parse_expression

FUZZ = settings(max_examples=400, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow,
                                                                         HealthCheck.function_scoped_fixture])
STATS = {"cli": 0, "cli_ok": 0, "expressions": 0, "scenes": 0}

RATIONAL_JUNK = ["0", "-1", "1/0", "nan", "NaN", "inf", "-inf", "1e400", "1e-400", "", " ", "abc", "1/8/2",
                 "0x10", "1_000", "½", "3.", ".5", "1e5", "9" * 250, "2/3", "7/2", "1/3", "1/7", "1/16", "1/8"]
EXPRESSIONS = ["x**4", "x**3", "16/81*x**2*(3-x)**2", "sin(x)", "exp(-50*x)", "tan(x/2)", "1/x", "log(x)",
               "__import__('os').system('true')", "lambda: 1", "x.real", "os.system", "y", "delta", "x**y",
               "1/0", "x/(x-x)", "x**99999", "2**64**64", "nan", "inf", "oo", "zoo", "I", "E", "pi*x", "",
               " ", "()", "x**", "**x", "x*(", "sqrt(-1)*x", "x;1", "x#", "'x'", "\"x\"", "x\x00", "\u00e9",
               "exp(1000*x)", "1e99999", "x" * 3000, "(" * 100 + "x" + ")" * 100, "sin", "sin()",
               "open('/etc/passwd')", "globals()", "[x]", "{x}", "x if x else 1", "x @ x", "x // 2", "x % 2"]


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse --help and friends
            code = exc.code if isinstance(exc.code, int) else 2
        except BaseException:
            raise AssertionError(f"traceback for {argv!r}:\n{traceback.format_exc()}") from None
    return code, out.getvalue(), err.getvalue()


def check_outcome(argv, code, stdout, stderr):
    assert code in (0, 2), (argv, code, stderr)
    assert "Traceback" not in stderr and "Traceback" not in stdout, argv
    if code == 2:
        lines = stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("pdcouple: error: "), (argv, stderr)


@pytest.fixture(autouse=True)
def _small_limits(monkeypatch):
    monkeypatch.setenv("PDCOUPLE_MAX_UNKNOWNS", "4000")
    monkeypatch.setenv("PDCOUPLE_MAX_EXACT_UNKNOWNS", "400")
    monkeypatch.setenv("PDCOUPLE_MAX_SECONDS", "5")
    monkeypatch.setenv("PDCOUPLE_MAX_MEMORY", "256M")


def _option(name, values):
    return st.tuples(st.just(name), st.sampled_from(values) | st.text(max_size=12))


OPTIONS = st.lists(st.one_of(
    _option("--method", ["MDCM", "MSCM", "VHCM", "FDM", "MDCM,VHCM", "mdcm", "", ",", "MDCM,,X"]),
    _option("--bc", ["mixed", "dirichlet", "neumann", ""]),
    _option("--solution", EXPRESSIONS),
    _option("--length", RATIONAL_JUNK + ["3", "4", "5/2"]),
    _option("--a", RATIONAL_JUNK + ["1", "1/2", "1/8", "3"]),
    _option("--b", RATIONAL_JUNK + ["2", "5/2", "23/8", "1"]),
    _option("--delta", RATIONAL_JUNK + ["1/8,1/16", "1/4", "1/3", "2/7", "1/8,", "1/64", "1/100000"]),
    _option("--m", ["1", "2", "3", "4", "8", "0", "-2", "4097", "10**9", "1e3", "2.5", "1,2", "999999999",
                    "99999999999"]),
    _option("--E", RATIONAL_JUNK + ["1", "1/1000000", "1000000000"]),
    _option("--variant", ["text", "published", "both"]),
    _option("--arithmetic", ["float64", "exact", "mpmath", "mpmath:20", "mpmath:5", "mpmath:10001", "mpmath:x",
                             "exact:3", "float32", ""]),
), max_size=7)


@FUZZ
@given(options=OPTIONS, json=st.booleans(), command=st.sampled_from(["solve"] * 8 + ["codegen", "bogus", ""]))
def test_cli_never_tracebacks(options, json, command):
    argv = [command] if command else []
    for name, value in options:
        argv += [name, value]
    if json:
        argv.append("--json")
    code, out, err = run_cli(argv)
    check_outcome(argv, code, out, err)
    STATS["cli"] += 1
    STATS["cli_ok"] += code == 0


@settings(max_examples=300, deadline=None, database=None)
@given(argv=st.lists(st.text(max_size=15), max_size=6))
def test_cli_random_argv(argv):
    if argv and argv[0] == "codegen" and "--check" not in argv:
        argv = ["codegen", "show"] + argv[1:]
    code, out, err = run_cli(argv)
    check_outcome(argv, code, out, err)
    STATS["cli"] += 1


@pytest.mark.parametrize("solution", EXPRESSIONS)
def test_hostile_solutions_through_the_cli(solution):
    argv = ["solve", "--solution", solution, "--delta", "1/4", "--m", "2", "--method", "MSCM", "--json"]
    code, out, err = run_cli(argv)
    check_outcome(argv, code, out, err)


def test_size_guard_refuses_large_grids(monkeypatch):
    monkeypatch.setenv("PDCOUPLE_MAX_UNKNOWNS", "1000")
    code, _, err = run_cli(["solve", "--delta", "1/1024", "--m", "4"])
    assert code == 2 and "PDCOUPLE_MAX_UNKNOWNS" in err and "unknowns" in err
    monkeypatch.setenv("PDCOUPLE_MAX_UNKNOWNS", "lots")
    code, _, err = run_cli(["solve"])
    assert code == 2 and err.startswith("pdcouple: error: PDCOUPLE_MAX_UNKNOWNS:")


# --- expression strings, directly ---------------------------------------------------------------

TOKENS = ["x", "y", "1", "2", "0", "3.5", "1e3", "1/0", "+", "-", "*", "/", "**", "^", "(", ")", ",", ".",
          "sin", "exp", "log", "sqrt", "tan", "pi", "e", "__import__", "lambda", "os", "import", "'", "[", "]",
          "nan", "inf", " ", "_", ":", ";", "=", "==", "!", "@", "%", "&", "|", "~", "<<", "\\", "\n"]


def parse_or_refuse(text):
    try:
        expr = parse_expression(text)
    except InputError as exc:
        assert exc.argument == "--solution" and "\n" not in exc.rule.replace(text, "")
        return None
    assert expr.free_symbols <= {sp_x()}, text
    return expr


def sp_x():
    from pdcouple.symbolic.expressions import x
    return x


@settings(max_examples=1500, deadline=None, database=None)
@given(tokens=st.lists(st.sampled_from(TOKENS), max_size=14))
def test_token_soup_is_parsed_or_refused(tokens):
    text = "".join(tokens)
    if text.count("**") + text.count("^") > 1:
        text = text.replace("**", "*").replace("^", "*")
    parse_or_refuse(text)
    STATS["expressions"] += 1


@settings(max_examples=800, deadline=None, database=None)
@given(text=st.text(max_size=40))
def test_arbitrary_text_is_parsed_or_refused(text):
    if text.count("**") + text.count("^") > 1:
        text = text.replace("**", "*").replace("^", "*")
    parse_or_refuse(text)
    STATS["expressions"] += 1


@pytest.mark.parametrize("text", EXPRESSIONS)
def test_hostile_expressions_never_reach_python(text, monkeypatch):
    import builtins
    calls = []
    real_import = builtins.__import__

    def spy(name, *args, **kw):
        if name in ("os", "subprocess", "shutil"):
            calls.append(name)
        return real_import(name, *args, **kw)
    monkeypatch.setattr(builtins, "__import__", spy)
    try:
        parse_expression(text)
    except InputError:
        pass
    except ValueError as exc:  # sympy's integer-string limit on huge literals; see the module docstring
        assert "digits" in str(exc)
    assert calls == []
    if any(word in text for word in ("__import__", "lambda", "open", "globals", ".real")):
        with pytest.raises(InputError):
            parse_expression(text)


@pytest.mark.parametrize("text", ["(((10**64)**64)**64)**64", "((10**64)**64)**64", "1e99999*x", "2**64**64",
                                  "x**(10**10)", "(2**400)**400*x"])
def test_power_towers_are_refused_by_the_size_rule(text):
    """Refused by the rule on digits or exponents, i.e. before the number is built (a tower that
    sympy evaluated would be accepted, or fail with another error)."""
    with pytest.raises(InputError) as info:
        parse_expression(text)
    assert info.value.argument == "--solution"
    assert "too large" in info.value.rule or "exponent" in info.value.rule, info.value.rule


LIMIT_VALUES = ["", " ", "0", "-1", "1", "7", "1_000", "1e6", "ten", "4000", "12G", "3T", "1.5", "0x10", "١٢",
                "9" * 18, "9" * 19, "9" * 5000, "1" + "0" * 4999, " 42 ", "4_0_0_0", "∞", "nan", "12 G"]
ENV_TEXT = st.text(alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=8)


@settings(max_examples=150, deadline=None, database=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(values=st.fixed_dictionaries({name: st.sampled_from(LIMIT_VALUES) | ENV_TEXT for name in
                                     ("PDCOUPLE_MAX_UNKNOWNS", "PDCOUPLE_MAX_EXACT_UNKNOWNS",
                                      "PDCOUPLE_MAX_MEMORY", "PDCOUPLE_MAX_SECONDS")}),
       arithmetic=st.sampled_from(["float64", "exact", "mpmath:20"]))
def test_limit_variables_never_traceback(values, arithmetic, monkeypatch):
    for name, value in values.items():
        monkeypatch.setenv(name, value)
    argv = ["solve", "--method", "MSCM", "--delta", "1/4", "--m", "2", "--arithmetic", arithmetic, "--json"]
    code, out, err = run_cli(argv)
    check_outcome(argv, code, out, err)
    if code == 2 and err.startswith("pdcouple: error: PDCOUPLE_"):
        assert len(err) < 400                                  # a 5 000-digit value is not echoed whole


# --- scene files --------------------------------------------------------------------------------

SCENE = """title = "fuzz"
[bar]
length = {length}
E = {E}
[load]
solution = {solution}
[boundary]
right = {right}
[nonlocal]
a = {a}
b = {b}
delta = {delta}
m = {m}
[methods]
use = {use}
[output]
want = {want}
"""

TOML_VALUES = ['"3"', '"1"', '"2"', '"1/8"', '3', '0.5', '"nan"', '"inf"', 'nan', 'inf', '-1', '"0"', '""', '[]',
               '["1/8"]', '[2]', '[0]', '["x"]', 'true', '{}', '"1/0"', '"1/3"', '1e400', '"__import__"',
               '"x**4"', '"sin(x)"', '"neumann"', '["dirichlet"]', '["MDCM"]', '["delta_max"]', '[4097]',
               '"1/100000"', '"1e400"', '99999999999999999999999']


@settings(max_examples=500, deadline=None, database=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(values=st.fixed_dictionaries({k: st.sampled_from(TOML_VALUES) for k in
                                     ("length", "E", "solution", "right", "a", "b", "delta", "m", "use", "want")}),
       garble=st.integers(min_value=-1, max_value=400))
def test_scene_loader_never_tracebacks(values, garble, tmp_path):
    scenes = pytest.importorskip("pdcouple.scenes")
    text = SCENE.format(**values)
    if garble >= 0:
        text = text[:garble] + text[garble + 1:]
    path = tmp_path / "fuzz.toml"
    path.write_text(text, encoding="utf-8")
    try:
        scenes.load_scene(path)
    except InputError as exc:
        assert "\n" not in str(exc).strip()
    STATS["scenes"] += 1


@pytest.mark.parametrize("content", [b"", b"\xff\xfe\x00", b"[bar]\nlength = '3'\n", b"title = 1\n", b"x = [",
                                     b"[bar]\nlength = \"3\"\n" * 2])
def test_scene_loader_bad_files(content, tmp_path):
    scenes = pytest.importorskip("pdcouple.scenes")
    path = tmp_path / "bad.toml"
    path.write_bytes(content)
    with pytest.raises(InputError):
        scenes.load_scene(path)


def test_scene_loader_missing_file(tmp_path):
    scenes = pytest.importorskip("pdcouple.scenes")
    with pytest.raises(InputError):
        scenes.load_scene(tmp_path / "nope.toml")


def test_report_fuzz_statistics():
    """Prints how many inputs the fuzz tests above ran (visible with -s)."""
    print(f"fuzz statistics: {STATS}")
