"""The safe expression parser: grammar, rejections (no code runs), limits, derivatives.

References are numpy written out here, independently of the parser: tables of valid and
rejected texts, derivatives of surface profiles against finite differences, round trips
through ``str`` and pickle, and hypothesis properties on arbitrary text and on random
expression trees.
"""

from __future__ import annotations

import ast
import builtins
import io
import math
import pickle
import re
import time
import tokenize
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, reject, settings
from hypothesis import strategies as st

import geometries.expressions as expressions
from geometries.expressions import (
    FUNCTIONS,
    MAX_DEPTH,
    MAX_EXPONENT,
    MAX_LENGTH,
    MAX_NODES,
    Expression,
    ExpressionError,
    parse,
)

# sympy is imported on first use (lazily, by geometries.expressions): paid here, not in the
# tests that time themselves
parse("x", ("x",)).derivative("x")(x=0.5)

# timing is asserted in the tests themselves; no example database written into the checkout
QUICK = settings(deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])

X = np.array([-2.3, -0.71, 0.37, 1.13, 2.9])
Y = np.array([[0.45], [-1.6]])  # broadcasts against X to (2, 5)
XY = ("x", "y")

# --------------------------------------------------------------------------------------
# valid expressions against numpy

VALID = [
    # precedence and associativity, as in Python
    ("-x**2", lambda x, y: -(x**2)),
    ("2**-1", lambda x, y: 0.5 + 0 * x),
    ("2**3**2", lambda x, y: 512.0 + 0 * x),
    ("2^3^2", lambda x, y: 512.0 + 0 * x),
    ("x^2", lambda x, y: x**2),
    ("-2**2", lambda x, y: -4.0 + 0 * x),
    ("(-2)**2", lambda x, y: 4.0 + 0 * x),
    ("x**-y", lambda x, y: np.abs(x) ** -y),  # evaluated where x > 0 below
    ("2**-x**2", lambda x, y: 2.0 ** (-(x**2))),
    ("1 - 2 - 3*x", lambda x, y: 1 - 2 - 3 * x),
    ("x / 2 / y", lambda x, y: x / 2 / y),
    ("x - (y - 1)", lambda x, y: x - (y - 1)),
    ("2*x**2*y", lambda x, y: 2 * x**2 * y),
    ("+x - -y", lambda x, y: x + y),
    ("--x", lambda x, y: x),
    ("x*-y", lambda x, y: -x * y),
    ("(x + y)**2", lambda x, y: (x + y) ** 2),
    ("-(x + y)", lambda x, y: -(x + y)),
    (" x\t+\ny ", lambda x, y: x + y),
    # numbers
    ("1 + 1.5 + .5 + 2. + 1e-3 + 1.0E+3 + 2e2", lambda x, y: 1205.001 + 0 * x),
    ("1E-400*x", lambda x, y: 0 * x),  # underflow is fine
    # built-in constants
    ("pi*x", lambda x, y: np.pi * x),
    ("e**x", lambda x, y: np.exp(x)),
    ("2*e", lambda x, y: 2 * np.e + 0 * x),
    # every function, aliases included
    ("sin(x)", lambda x, y: np.sin(x)),
    ("cos(x)", lambda x, y: np.cos(x)),
    ("tan(x)", lambda x, y: np.tan(x)),
    ("exp(x)", lambda x, y: np.exp(x)),
    ("log(x)", lambda x, y: np.log(x)),
    ("sqrt(x)", lambda x, y: np.sqrt(x)),
    ("abs(x)", lambda x, y: np.abs(x)),
    ("sinh(x)", lambda x, y: np.sinh(x)),
    ("cosh(x)", lambda x, y: np.cosh(x)),
    ("tanh(x)", lambda x, y: np.tanh(x)),
    ("arcsin(x/3)", lambda x, y: np.arcsin(x / 3)),
    ("asin(x/3)", lambda x, y: np.arcsin(x / 3)),
    ("arccos(x/3)", lambda x, y: np.arccos(x / 3)),
    ("acos(x/3)", lambda x, y: np.arccos(x / 3)),
    ("arctan(x)", lambda x, y: np.arctan(x)),
    ("atan(x)", lambda x, y: np.arctan(x)),
    ("atan2(y, x)", lambda x, y: np.arctan2(y, x)),
    ("arctan2(y, x)", lambda x, y: np.arctan2(y, x)),
    ("sin(cos(x) + 1) * exp(-y**2)", lambda x, y: np.sin(np.cos(x) + 1) * np.exp(-(y**2))),
    # domain errors give nan, never complex numbers or exceptions
    ("sqrt(x - 10)", lambda x, y: np.full(np.broadcast(x, y).shape, np.nan)),
    ("log(-1)*x", lambda x, y: np.nan * x),
    ("x/0", lambda x, y: np.where(x > 0, np.inf, -np.inf)),
    ("(-8)**(1/3)*x", lambda x, y: np.nan * x),
]

HANG = 5.0
"""Seconds within which a hostile text is refused: a guard against inputs that would
exhaust the machine (an exponent tower formed, a recursion that runs away), not a speed
test (those are benchmarks); generous so that a loaded machine does not fail it."""


@pytest.mark.parametrize(("text", "reference"), VALID, ids=[t for t, _ in VALID])
def test_valid_expressions_match_numpy(text, reference):
    expression = parse(text, XY)
    x = np.abs(X) if "**-y" in text else X
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # evaluation warns of nothing, nan and inf included
        value = expression(x=x, y=Y)
    with np.errstate(all="ignore"):
        expected = np.broadcast_to(reference(x, Y), (2, 5))
    assert value.dtype == np.float64
    assert value.shape == (2, 5)
    np.testing.assert_allclose(value, expected, rtol=1e-14, atol=1e-300, equal_nan=True)


def test_scene_expressions_with_constants():
    """The two uses in scene files: initial conditions and surface profiles."""
    theta1, theta2 = np.meshgrid(np.linspace(0, 2 * np.pi, 7), np.linspace(0, np.pi, 5))
    initial = parse("0.1*cos(12*theta2) + 0.05*sin(3*theta1)", ("theta1", "theta2"))
    np.testing.assert_allclose(
        initial(theta1=theta1, theta2=theta2),
        0.1 * np.cos(12 * theta2) + 0.05 * np.sin(3 * theta1),
        rtol=1e-15,
    )
    constants = {"a": 40, "c": 60.0}
    r = parse("a*sin(theta2)", ("theta2",), constants)
    z = parse("c*cos(theta2)", ("theta2",), constants)
    t = np.linspace(0, np.pi, 9)
    np.testing.assert_allclose(r(theta2=t), 40 * np.sin(t), rtol=1e-15)
    np.testing.assert_allclose(z(theta2=t), 60 * np.cos(t), rtol=1e-15)
    # constants are substituted at parse time, constant subtrees folded
    assert str(r) == "40*sin(theta2)"
    assert str(parse("2*pi*x + c/4", ("x",), constants)) == "6.283185307179586*x + 15"
    assert parse("a*x", ("x",), {"a": 2}) == parse("2*x", ("x",))


def test_bare_numbers_and_constant_expressions():
    assert parse(3)() == 3.0
    assert parse(-0.25)() == -0.25
    assert parse(np.float64(1.5))() == 1.5
    assert parse(3).text == "3"
    value = parse("2*pi")()
    assert value.shape == () and value.dtype == np.float64
    # a constant expression takes the broadcast shape of the values it is given
    assert parse("2", ("x", "y"))(x=np.zeros((3, 1)), y=np.zeros(4)).shape == (3, 4)
    assert parse("x", ("x", "y"))(x=np.zeros(3), y=np.zeros((2, 1))).shape == (2, 3)
    assert parse("7", ("x",)).is_constant and not parse("x", ("x",)).is_constant


def test_evaluation_returns_a_new_float_array_and_checks_its_values():
    expression = parse("x", XY)
    x = np.arange(3.0)
    result = expression(x=x)
    assert result is not x and not np.shares_memory(result, x)
    assert expression(x=[1, 2])[1] == 2.0 and expression(x=True) == 1.0
    with pytest.raises(ExpressionError, match="no value given for the variable"):
        parse("x + y", XY)(x=1.0)
    with pytest.raises(ExpressionError, match="not variables"):
        expression(x=1.0, z=2.0)
    with pytest.raises(ExpressionError, match="real numbers"):
        expression(x=1j)
    with pytest.raises(ExpressionError, match="real numbers"):
        expression(x="abc")
    with pytest.raises(ExpressionError, match="broadcast"):
        parse("x + y", XY)(x=np.zeros(3), y=np.zeros(4))
    # a variable named like Python's self parameter is fine
    assert parse("self + 1", ("self",))(self=1.0) == 2.0


def test_free_variables_and_declared_variables():
    expression = parse("sin(theta2) + 0*1", ("theta1", "theta2"))
    assert expression.variables == ("theta1", "theta2")
    assert expression.free_variables == frozenset({"theta2"})
    # sympy simplifies 0*x to 0 (float64 would give nan for x = inf): no variable used
    assert parse("0*theta1", ("theta1",)).free_variables == frozenset()


# --------------------------------------------------------------------------------------
# rejected inputs: ExpressionError, nothing else, and no code runs

MARKER = "MARKER"
REJECTED = [
    "__import__('os').system('touch MARKER')",
    '__import__("os").system("touch MARKER")',
    'exec(\'open("MARKER", "w")\')',
    "eval('1')",
    "open('MARKER', 'w')",
    "().__class__.__bases__",
    "x.real",
    "x[0]",
    '"a"',
    "'a'",
    "lambda: 1",
    "1 if 1 else 2",
    "x == 1",
    "x = 1",
    "x and y",
    "x or y",
    "not x",
    "x < 1",
    "x % 2",
    "x // 2",
    "x @ y",
    "x; y",
    "f(x)",
    "g(x)",
    "sin()",
    "sin(x, x)",
    "atan2(x)",
    "atan2(x, y, x)",
    "sin",
    "sin x",
    "x(2)",
    "pi(2)",
    "2 x",
    "2x",
    "x y",
    "(x)(y)",
    "1j",
    "1J",
    "0x10",
    "0b1",
    "1_0",
    "1e",
    "1e+",
    "1.2.3",
    "1e999",
    "1" * 400,
    "9**9**9**9",
    "2**2000",
    "x**1025",
    "x**-2000",
    "x**(1e308*10)",
    "x**log(-1)",
    "10**400",
    "(",
    ")",
    "(x",
    "x)",
    "()",
    "x +",
    "* x",
    "x ** ",
    "x,y",
    "",
    "   ",
    "\u00b2",
    "x\u00b2",
    "\u0661",  # an Arabic-Indic digit
    "\u03b8",  # Greek theta is not a name
    "x\x00",
    "(" * 10000,
    "-" * 10000 + "x",
    "(" * 3000 + "x" + ")" * 3000,
    "(" * 1999 + "x" + ")" * 1999,
    "-" * 3000 + "x",
    "+" * 100 + "x",
    "sin(" * 100 + "x" + ")" * 100,
    "x" + "**x" * 100,
    "x" * 5000,
    "x+" * 2500 + "x",
    "x+" * 1999 + "x",  # under MAX_LENGTH, over MAX_NODES
    "unknown",
    "theta3",
]


@pytest.mark.parametrize("text", REJECTED, ids=[repr(t)[:40] for t in REJECTED])
def test_rejected_texts_raise_expression_error_and_run_no_code(text, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    start = time.perf_counter()
    with pytest.raises(ExpressionError) as info:
        parse(text, XY)
    assert time.perf_counter() - start < HANG
    assert not (tmp_path / MARKER).exists()
    assert str(info.value)


def test_no_code_runs_even_through_the_builtins(monkeypatch):
    """Parsing, printing, evaluating and differentiating run no code made from the text.

    The two uses of the builtins allowed: ``ast.parse`` (``compile`` with PyCF_ONLY_AST,
    which builds a syntax tree and runs nothing) and ``sympy.lambdify``, which compiles and
    runs the numpy code that sympy prints from the built sympy tree; that code holds none
    of the text's names, only the function's arguments and numpy functions.
    """
    real_compile, real_exec = builtins.compile, builtins.exec
    generated = []

    def checked_compile(source, filename, mode, flags=0, *args, **kwargs):
        if not flags & ast.PyCF_ONLY_AST:
            assert filename.startswith("<lambdifygenerated-"), (filename, source)
            generated.append(source)
        return real_compile(source, filename, mode, flags, *args, **kwargs)

    def checked_exec(code, *args, **kwargs):
        if isinstance(code, str):  # lambdify's "from numpy import sin" lines
            assert re.fullmatch(r"from numpy import \w+", code), code
        else:
            assert code.co_filename.startswith("<lambdifygenerated-"), code
        return real_exec(code, *args, **kwargs)

    def forbidden(*args, **kwargs):
        raise AssertionError("code was executed")

    parse("x + y", XY).derivative("x")(x=X, y=0.5)  # sympy's lazy imports happen here
    texts = [*REJECTED[:20], *(t for t, _ in VALID)]
    with monkeypatch.context() as patch:
        patch.setattr(builtins, "eval", forbidden)
        patch.setattr(builtins, "compile", checked_compile)
        patch.setattr(builtins, "exec", checked_exec)
        for text in texts:
            try:
                expression = parse(text, XY)
            except ExpressionError:
                continue
            str(expression)
            expression(x=X, y=0.5)
            expression.derivative("x")(x=X, y=0.5)
    assert generated
    for source in generated:
        assert "__" not in source and "import" not in source and "open" not in source


def test_the_module_uses_no_evaluator():
    """A guard on the source: no eval/exec/compile (re.compile aside) and none of sympy's
    text parsers (sympify, parse_expr, S(...)); lambdify only on the built tree."""
    source = Path(expressions.__file__).read_text()
    forbidden = {"eval", "exec", "literal_eval", "sympify", "parse_expr", "S", "__import__"}
    previous = None
    for token in tokenize.generate_tokens(io.StringIO(source).readline):
        if token.type == tokenize.NAME:
            assert token.string not in forbidden, token
            if token.string == "compile":
                assert previous is not None and previous.string == ".", token  # re.compile
        if token.type not in (tokenize.NL, tokenize.NEWLINE, tokenize.COMMENT):
            previous = token
    assert source.count("lambdify(") == 1 and "lambdify(symbols, self.tree" in source


@pytest.mark.parametrize(
    "value", [None, True, False, [1], ("x",), b"x", bytearray(b"x"), {"x": 1}, 1 + 2j, object()]
)
def test_non_text_input_is_rejected(value):
    with pytest.raises(ExpressionError, match="must be a string or a number"):
        parse(value)


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, 10**400])
def test_non_finite_numbers_are_rejected(value):
    with pytest.raises(ExpressionError):
        parse(value)


@pytest.mark.parametrize(
    ("variables", "constants", "match"),
    [
        (("x",), {"sin": 1.0}, "reserved"),
        (("x",), {"pi": 3.0}, "reserved"),
        (("x",), {"e": 3.0}, "reserved"),
        (("x",), {"a": math.nan}, "finite"),
        (("x",), {"a": math.inf}, "finite"),
        (("x",), {"a": 10**400}, "finite"),
        (("x",), {"a": True}, "real number"),
        (("x",), {"a": "1"}, "real number"),
        (("x",), {"a": None}, "real number"),
        (("x",), {"a": 1j}, "real number"),
        (("x",), {"x": 1.0}, "name of a variable"),
        (("x",), {"a b": 1.0}, "not a name"),
        (("x",), {1: 1.0}, "not a name"),
        (("x",), [("a", 1.0)], "mapping"),
        (("sin",), None, "reserved"),
        (("pi",), None, "reserved"),
        (("1x",), None, "not a name"),
        (("x-y",), None, "not a name"),
        (("\u03b8",), None, "not a name"),
        (("x", "x"), None, "repeat"),
        ("xy", None, "sequence of names"),
        (3, None, "sequence of names"),
        ((None,), None, "not a name"),
    ],
)
def test_invalid_variables_and_constants_are_rejected(variables, constants, match):
    with pytest.raises(ExpressionError, match=match):
        parse("1", variables, constants)


def test_constants_accept_numpy_numbers():
    expression = parse("a*b*x", ("x",), {"a": np.float64(2.0), "b": np.int64(3)})
    assert expression(x=1.0) == 6.0


def test_error_messages_say_what_where_and_what_is_allowed():
    with pytest.raises(ExpressionError) as info:
        parse("R*sin(thet2)", ("theta1", "theta2"), {"R": 3.0})
    message = str(info.value)
    assert info.value.position == 6
    assert "'thet2'" in message and "position 6" in message
    assert "did you mean 'theta2'" in message
    assert "theta1, theta2" in message and "R, pi, e" in message and "sinh" in message
    with pytest.raises(ExpressionError, match="did you mean 'sin'"):
        parse("sine(x)", ("x",))
    with pytest.raises(ExpressionError, match=r"unexpected character '\[' at position 1; "):
        parse("x[0]", ("x",))
    with pytest.raises(ExpressionError, match=r"takes 2 arguments, not 1") as info:
        parse("1 + atan2(x)", ("x",))
    assert info.value.position == 4
    with pytest.raises(ExpressionError, match="no implicit multiplication"):
        parse("2 x", ("x",))
    with pytest.raises(ExpressionError, match="malformed number '2e'"):
        parse("2e", ("x",))
    with pytest.raises(ExpressionError, match="close the '\\(' at position 3"):
        parse("sin(x", ("x",))
    with pytest.raises(ExpressionError, match=f"at most {MAX_DEPTH} levels") as info:
        parse("(" * 100 + "x" + ")" * 100, ("x",))
    assert info.value.position == MAX_DEPTH
    # the error pickles, position included
    copy = pickle.loads(pickle.dumps(info.value))
    assert str(copy) == str(info.value) and copy.position == MAX_DEPTH


# --------------------------------------------------------------------------------------
# limits


@pytest.mark.parametrize(
    "make",
    [
        lambda n: "(" * n + "x" + ")" * n,
        lambda n: "-" * n + "x",
        lambda n: "+" * n + "x",
        lambda n: "sin(" * n + "x" + ")" * n,
        lambda n: "x" + "**x" * n,
        lambda n: "2" + "^1" * n,
        lambda n: "(-" * (n // 2) + "x" + ")" * (n // 2),  # two levels a pair
    ],
    ids=["parentheses", "minus", "plus", "calls", "powers", "numeric-powers", "mixed"],
)
def test_nesting_up_to_max_depth_is_accepted_and_deeper_is_not(make):
    parse(make(MAX_DEPTH), ("x",))
    start = time.perf_counter()
    with pytest.raises(ExpressionError, match="nested too deeply"):
        parse(make(MAX_DEPTH + 2), ("x",))
    with pytest.raises(ExpressionError, match="nested too deeply"):
        parse(make(600), ("x",))
    assert time.perf_counter() - start < HANG


def test_size_limits():
    parse("x" + " " * (MAX_LENGTH - 1), ("x",))
    with pytest.raises(ExpressionError, match=f"at most {MAX_LENGTH}"):
        parse("x" + " " * MAX_LENGTH, ("x",))
    terms = MAX_NODES - 1  # a sum of n variables is n + 1 nodes of the syntax tree
    assert parse("+".join(["x"] * terms), ("x",)).size == 3  # sympy: 1999*x
    with pytest.raises(ExpressionError, match=f"more than {MAX_NODES} nodes"):
        parse("+".join(["x"] * (terms + 1)), ("x",))


def test_constant_exponents_are_bounded_and_folded_from_the_right():
    assert parse(f"x**{MAX_EXPONENT:g}", ("x",))(x=1.0) == 1.0
    assert parse(f"x**-{MAX_EXPONENT:g}", ("x",))(x=1.0) == 1.0
    assert parse("2**1023")() == 2.0**1023
    assert parse("x**(2**10)", ("x",))(x=1.0) == 1.0
    assert parse("x**y", XY)(x=2.0, y=2000.0) == np.inf  # variable exponents are not bounded
    for text, match in [
        ("x**1024.5", "|p| <= 1024"),
        ("2**2**2**2**2", "|p| <= 1024"),  # 2**65536 is never formed
        ("9**9**9**9", "3.8742e\\+08"),
        ("2**1024", "overflows to inf"),
        ("0**-1", "overflows to inf"),
        ("x**(1/0)", "finite"),
    ]:
        start = time.perf_counter()
        with pytest.raises(ExpressionError, match=match):
            parse(text, ("x",))
        assert time.perf_counter() - start < HANG


# --------------------------------------------------------------------------------------
# derivatives


def central(f, t, h):
    return (f(t + h) - f(t - h)) / (2 * h)


PROFILES = [
    ("R*sin(theta2)", {"R": 30.0}),
    ("R1 + R2*cos(theta2)", {"R1": 3.0, "R2": 1.0}),
    ("(1 + 0.3*cos(theta2)**2)*sin(theta2)", {}),
    ("exp(-theta2**2)", {}),
    ("theta2**theta2", {}),
    ("sqrt(1+theta2**2)", {}),
    ("atan2(sin(theta2), 2*cos(theta2))", {}),
    ("log(2+sin(theta2))", {}),
    ("abs(theta2-1)", {}),
    ("a*sin(theta2)/(1 + b*cos(theta2))", {"a": 2.0, "b": 0.4}),
    ("tan(theta2/4) + tanh(theta2) + sinh(theta2) - cosh(theta2/2)", {}),
    ("arcsin(theta2/4) + arccos(theta2/5) + arctan(theta2)", {}),
    ("theta2**2.5 - 1/(1 + theta2) + (1 + theta2)**-2", {}),
    ("2**theta2 + theta2**(1/3)", {}),
]
THETA2 = np.array([0.21, 0.43, 0.86, 1.29, 1.57, 1.93, 2.37, 2.91])  # away from theta2 = 1


@pytest.mark.parametrize(("text", "constants"), PROFILES, ids=[t for t, _ in PROFILES])
def test_derivatives_of_profiles_match_finite_differences(text, constants):
    r = parse(text, ("theta2",), constants)
    d1 = r.derivative("theta2")
    d2 = d1.derivative("theta2")

    def f(t):
        return r(theta2=t)

    h = 1e-5
    np.testing.assert_allclose(d1(theta2=THETA2), central(f, THETA2, h), rtol=1e-7, atol=1e-8)
    np.testing.assert_allclose(
        d2(theta2=THETA2), central(lambda t: d1(theta2=t), THETA2, h), rtol=1e-7, atol=1e-8
    )
    h2 = 1e-3  # second differences of the function itself
    second = (f(THETA2 + h2) - 2 * f(THETA2) + f(THETA2 - h2)) / h2**2
    np.testing.assert_allclose(d2(theta2=THETA2), second, rtol=1e-5, atol=1e-5)
    # light simplification keeps typical second derivatives small
    assert d2.size <= 80, str(d2)
    assert parse(str(d2), ("theta2",)) == d2


def test_the_derivative_of_abs_of_a_product_is_the_sign_rule():
    """sympy's rule for |f| with f not known real brings in re, im and arg (a random tree
    found abs(x*log(x)) refused as "too large"); on real values it is sign(f) f'."""
    x = np.array([0.3, 0.5, 2.0, 3.0])
    derivative = parse("abs(x*log(x))", ("x",)).derivative("x")
    np.testing.assert_allclose(
        derivative(x=x), np.sign(x * np.log(x)) * (np.log(x) + 1), rtol=1e-14
    )


def test_derivatives_are_simplified():
    def d(text, constants=None):
        return str(parse(text, ("theta2",), constants).derivative("theta2"))

    assert d("R*sin(theta2)", {"R": 40}) == "40*cos(theta2)"
    assert d("40*cos(theta2)") == "-40*sin(theta2)"
    assert d("R1 + R2*cos(theta2)", {"R1": 3, "R2": 1}) == "-sin(theta2)"
    assert d("theta2**3") == "3*theta2**2"
    assert d("theta2**2") == "2*theta2"
    assert d("theta2") == "1" and d("7") == "0" and d("pi*2") == "0"
    assert d("exp(-theta2**2)") == "-2*theta2*exp(-theta2**2)"  # sympy's order of factors
    assert d("theta2**theta2") == "theta2**theta2*(log(theta2) + 1)"
    assert d("0*theta2 + theta2*1") == "1"
    assert d("abs(theta2)") == "theta2/abs(theta2)"
    e = parse("sin(theta1)*theta2", ("theta1", "theta2"))
    assert str(e.derivative("theta1")) == "theta2*cos(theta1)"
    assert e.derivative("theta1").derivative("theta2").derivative("theta2").is_constant
    with pytest.raises(ExpressionError, match="the variables are theta1, theta2"):
        e.derivative("x")


@pytest.mark.slow  # over 4 s in the quick tier
def test_derivatives_of_nested_expressions_stay_polynomial():
    """Second derivatives within the parsing limits finish fast: no exponential growth.

    (sympy repeats subtrees where the old hand-written tree shared them, so the nesting is
    at the lower MAX_DEPTH and a product of 12 rather than 29 factors.)
    """
    half = MAX_DEPTH // 2
    cases = [
        "sin(" * MAX_DEPTH + "x" + ")" * MAX_DEPTH,
        "exp(" * MAX_DEPTH + "x" + ")" * MAX_DEPTH,
        "".join("sin(1 + x*(" for _ in range(half)) + "x" + "))" * half,  # two levels each
        "x" + "**x" * MAX_DEPTH,
        "".join(f"sin({k}*x)*" for k in range(1, 13)) + "x",
        "atan2(" * half + "x" + ", x)" * half,
    ]
    for text in cases:
        start = time.perf_counter()
        expression = parse(text, ("x",))
        d2 = expression.derivative("x").derivative("x")
        value = d2(x=np.linspace(0.1, 0.9, 50))
        assert time.perf_counter() - start < HANG, text
        assert value.shape == (50,)
        assert d2.height <= expressions.MAX_HEIGHT
    # far inside the limits too, but the derivative would be huge: refused quickly
    for text in [
        "".join(f"sin({k}*x)*" for k in range(1, 30)) + "x",
        "*".join(f"sin({k}*x)" for k in range(1, 200)),
        "atan2(" * MAX_DEPTH + "x" + ", 1 + x)" * MAX_DEPTH,
    ]:
        start = time.perf_counter()
        with pytest.raises(ExpressionError, match="too large"):
            parse(text, ("x",)).derivative("x").derivative("x")
        assert time.perf_counter() - start < HANG


def test_deep_trees_do_not_hit_the_recursion_limit():
    """Equality, hashing, printing, pickling, evaluation and derivatives of the deepest trees."""
    text = "x"
    for _ in range(MAX_DEPTH - 1):
        text = f"sin(1 + 2*{text}**x)"  # a sum, a product, a power and a call a level
    expression = parse(text, ("x",))
    assert expression.height > 3 * MAX_DEPTH

    def nested(levels, check):
        return nested(levels - 1, check) if levels else check()

    def check():
        again = parse(str(expression), ("x",))
        assert again == expression and hash(again) == hash(expression)
        assert pickle.loads(pickle.dumps(expression)) == expression
        assert np.isfinite(expression(x=0.5))
        assert np.isfinite(expression.derivative("x")(x=0.5))
        return True

    assert nested(300, check)  # with 300 frames in use already


# --------------------------------------------------------------------------------------
# round trip, pickling, immutability

ROUND_TRIP = [
    *(t for t, _ in VALID),
    "x - (y + 1)",
    "(x - y) - 1",
    "x/(y*2)",
    "(x/y)*2",
    "(x**y)**2",
    "x**y**2",
    "x**(-y)",
    "(-x)**y",
    "-(-x)",
    "-(x*y)",
    "(-2)**x",
    "x*(-2)",
    "x - (-2)",
    "1e-300*x + 1.5e300*y",
    "0.1 + 0.2*x",
    "1/(-0)*x",
]


@pytest.mark.parametrize("text", ROUND_TRIP)
def test_str_parses_back_to_an_equal_expression(text):
    expression = parse(text, XY)
    again = parse(str(expression), XY)
    assert again == expression and hash(again) == hash(expression)
    assert str(again) == str(expression)
    with np.errstate(all="ignore"):
        np.testing.assert_array_equal(again(x=X, y=Y), expression(x=X, y=Y))
    derivative = expression.derivative("x")
    assert parse(str(derivative), XY) == derivative


@pytest.mark.parametrize("text", ["0.1*cos(12*theta2) + 0.05*sin(3*theta1)", "7", "theta1"])
def test_expressions_pickle_and_are_immutable(text):
    expression = parse(text, ("theta1", "theta2"))
    for value in (expression, expression.derivative("theta2"), expression.tree):
        copy = pickle.loads(pickle.dumps(value))
        assert copy == value and hash(copy) == hash(value) and str(copy) == str(value)
    copy = pickle.loads(pickle.dumps(expression))
    assert copy.text == expression.text and copy.variables == expression.variables
    with pytest.raises(AttributeError):
        expression.text = "x"  # type: ignore[misc]
    with pytest.raises(AttributeError):
        expression.tree = expression.tree  # type: ignore[misc]
    assert len({expression, parse(text, ("theta1", "theta2"))}) == 1


def test_equality_ignores_the_original_text_but_not_the_variables():
    assert parse("x  +  1", ("x",)) == parse("x+1", ("x",))
    assert parse("x+1", ("x",)).text == "x+1"
    assert parse("x+1", ("x",)) != parse("x+1", ("x", "y"))
    assert parse("x+1", ("x",)) == parse("1+x", ("x",))  # sympy's canonical order
    assert parse("2*x", ("x",)) != parse("2.5*x", ("x",))
    assert parse("x", ("x",)) != "x"
    assert repr(parse("x+1", ("x",))) == "Expression('x + 1', variables=('x',))"
    assert isinstance(parse("x", ("x",)), Expression)


def test_functions_lists_every_name():
    assert set(FUNCTIONS) == {
        *("sin cos tan exp log sqrt abs sinh cosh tanh arcsin asin arccos acos".split()),
        *("arctan atan atan2 arctan2".split()),
    }
    for name in FUNCTIONS:
        arguments = "x, y" if "2" in name else "x/9"
        assert np.isfinite(parse(f"{name}({arguments})", XY)(x=0.3, y=0.4))


# --------------------------------------------------------------------------------------
# hypothesis: arbitrary text

ALPHABET = "0123456789.eE+-*/^() ,xyzsincoexplgqrtabhp_"


def assert_only_expression_errors_and_fast(text):
    start = time.perf_counter()
    try:
        expression = parse(text, ("x", "y", "z"), {"a": 2.0})
    except ExpressionError:
        pass
    else:
        with np.errstate(all="ignore"):
            value = expression(x=X, y=0.5, z=1.5)
        assert value.dtype == np.float64
        assert parse(str(expression), ("x", "y", "z")) == expression
    assert time.perf_counter() - start < HANG


@settings(QUICK, max_examples=300)
@given(st.text(max_size=300))
def test_arbitrary_text_raises_only_expression_error(text):
    assert_only_expression_errors_and_fast(text)


@settings(QUICK, max_examples=600)
@given(st.text(alphabet=ALPHABET, max_size=200))
def test_text_from_the_grammar_alphabet_raises_only_expression_error(text):
    assert_only_expression_errors_and_fast(text)


# --------------------------------------------------------------------------------------
# hypothesis: random expression trees, printed here and evaluated here with numpy

UNARY = {
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
    "exp": np.exp,
    "log": np.log,
    "sqrt": np.sqrt,
    "abs": np.abs,
    "sinh": np.sinh,
    "cosh": np.cosh,
    "tanh": np.tanh,
    "arcsin": np.arcsin,
    "asin": np.arcsin,
    "arccos": np.arccos,
    "acos": np.arccos,
    "arctan": np.arctan,
    "atan": np.arctan,
}
BINARY = {"+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide}

# no 0 (0*y == 0 exactly puts atan2 on its branch cut, where sympy's exact pi and float64's
# signed zeros part ways) and nothing below 1e-50 (sympy combines constants exactly, c*c or
# 1/c, where float64 would underflow in between)
numbers = st.one_of(
    st.integers(-9, 9).filter(bool).map(float),
    st.floats(-10, 10, allow_nan=False, allow_infinity=False).filter(lambda v: abs(v) > 1e-50),
)
leaves = st.one_of(
    st.tuples(st.just("number"), numbers),
    st.tuples(st.just("variable"), st.sampled_from(["x", "y"])),
)


def extend(children):
    return st.one_of(
        st.tuples(st.just("binary"), st.sampled_from(sorted(BINARY)), children, children),
        st.tuples(st.just("negative"), children),
        st.tuples(
            st.just("power"),
            st.sampled_from(["**", "^"]),
            children,
            st.sampled_from([-3, -2, -1, 0, 1, 2, 3, 0.5, 1.5]),
        ),
        st.tuples(st.just("call"), st.sampled_from(sorted(UNARY)), children),
        st.tuples(st.just("atan2"), st.sampled_from(["atan2", "arctan2"]), children, children),
    )


trees = st.recursive(leaves, extend, max_leaves=10)


def depth(tree) -> int:
    return 1 + max((depth(t) for t in tree[1:] if isinstance(t, tuple)), default=0)


def text_of(tree) -> str:
    """Fully parenthesised text of a test tree."""
    match tree:
        case ("number", value):
            return f"({value!r})"
        case ("variable", name):
            return name
        case ("binary", op, a, b):
            return f"({text_of(a)} {op} {text_of(b)})"
        case ("negative", a):
            return f"(-{text_of(a)})"
        case ("power", op, a, p):
            return f"({text_of(a)}){op}({p!r})"
        case ("call", name, a):
            return f"{name}({text_of(a)})"
        case ("atan2", name, a, b):
            return f"{name}({text_of(a)}, {text_of(b)})"
    raise AssertionError(tree)


def reference(tree, x, y, scale=1.0):
    """numpy evaluation of a test tree, independent of the parser; ``scale`` multiplies
    every number (1 +- 2**-52 shows how much one rounding of a constant changes the value).
    sympy has no -0.0 (which atan2's branch cut tells from 0.0): each value gets + 0.0."""

    def value(tree):
        return signed(tree) + 0.0

    def signed(tree):
        match tree:
            case ("number", number):
                return np.float64(number) * scale
            case ("variable", name):
                return x if name == "x" else y
            case ("binary", op, a, b):
                return BINARY[op](value(a), value(b))
            case ("negative", a):
                return np.negative(value(a))
            case ("power", _, a, p):
                return np.power(value(a), np.float64(p))
            case ("call", name, a):
                return UNARY[name](value(a))
            case ("atan2", _, a, b):
                a, b = value(a), value(b)
                if np.iscomplexobj(a) or np.iscomplexobj(b):  # analytic continuation
                    return -1j * np.log((b + 1j * a) / np.sqrt(a * a + b * b))
                return np.arctan2(a, b)
        raise AssertionError(tree)

    return value(tree)


def assert_matches_reference(tree, value):
    """``value`` is numpy's reference to 1e-12, or differs by no more than rounding a
    constant once does: sympy computes in its own order (x/c as x*(1/c), constants
    collected), which cos(x/1e-5), say, amplifies beyond 1e-12."""
    expected = np.broadcast_to(reference(tree, POINTS, Y0), POINTS.shape)
    spread = np.zeros(POINTS.shape)
    for scale in (1 + 2.0**-52, 1 - 2.0**-52):
        change = np.abs(reference(tree, POINTS, Y0, scale) - expected)
        spread = np.maximum(spread, np.where(np.isnan(change), np.inf, change))
    error = np.abs(value - expected)
    ok = (value == expected) | (np.isnan(value) & np.isnan(expected))
    ok |= (error <= 1e-12 * np.abs(expected) + 1e-15) | (error <= 4 * spread)  # tan(pi)
    # a pole: tan(pi/2) with sympy's exact pi/2 is inf or nan (zoo), with float64's 1.6e16
    ok |= ~np.isfinite(value) & (np.abs(expected) > 1e15) & ~(value * expected < 0)
    # where float64 gives nan, sympy may have simplified the domain error away (exp(log(z))
    # == z, sqrt(x)**2 == x: identities of complex numbers); then the value is real there
    analytic = np.broadcast_to(reference(tree, POINTS + 0j, Y0 + 0j), POINTS.shape)
    real = np.abs(np.imag(analytic)) <= 1e-9 * (1 + np.abs(analytic))
    ok |= np.isnan(expected) & real & (np.abs(value - analytic.real) <= 1e-9 * (1 + np.abs(value)))
    assert np.all(ok), (value[~ok], expected[~ok], spread[~ok])


POINTS = np.array([-2.71, -1.37, -0.43, 0.29, 0.83, 1.61, 2.47])
Y0 = 0.77


@pytest.mark.slow  # > 4.5 s in the quick tier
@settings(QUICK, max_examples=300)
@given(trees)
def test_random_trees_print_parse_evaluate_and_differentiate(tree):
    if depth(tree) > MAX_DEPTH // 2:  # the text nests at most two levels a level of tree
        reject()
    text = text_of(tree)
    try:
        expression = parse(text, XY)
    except ExpressionError as err:
        # the one refusal a small tree can meet: a power of numbers that overflows
        assert "overflows to inf" in str(err), (text, err)
        reject()
    with np.errstate(all="ignore"):
        assert_matches_reference(tree, expression(x=POINTS, y=Y0))
        assert parse(str(expression), XY) == expression

        # the derivative against central differences, where both are finite and converged
        derivative = expression.derivative("x")
        try:
            assert parse(str(derivative), XY) == derivative
        except ExpressionError as err:
            # cosh(512)**2 in d/dx atan2(x, cosh(512)): fine to evaluate (inf), refused
            # when parsed
            assert "overflows to inf" in str(err), (text, str(derivative), err)
        h = 1e-4

        def f(t):
            return np.broadcast_to(reference(tree, t, Y0), t.shape)

        fd_h = central(f, POINTS, h)
        fd_half = central(f, POINTS, h / 2)
        d = derivative(x=POINTS, y=Y0)
        d_left, d_right = derivative(x=POINTS - h, y=Y0), derivative(x=POINTS + h, y=Y0)
        scale = 1 + np.abs(fd_half)
        usable = np.isfinite(fd_h) & np.isfinite(fd_half) & np.isfinite(d)
        usable &= np.isfinite(d_left) & np.isfinite(d_right)
        usable &= np.abs(f(POINTS)) < 1e4 * scale  # round-off of the differences is small
        usable &= np.abs(fd_h - fd_half) <= 1e-6 * scale  # differences converged
        usable &= (fd_h != 0) | (fd_half != 0)  # x not absorbed, as in cos(x + 1e300)
        usable &= np.abs(d_right - d_left) <= 1e-3 * (1 + np.abs(d))  # no kink nearby
        error = np.abs(d - fd_half)
    assert np.all(error[usable] <= 1e-5 * scale[usable]), (text, str(derivative))
