"""Safe parser for the small mathematical expressions of scene files, on ``ast`` and sympy.

Scene expressions (``"0.1*cos(12*theta2)"``) are data, never run as Python: scanned, parsed by
``ast.parse`` (which runs nothing) and built into sympy node by node, each node checked against
the whitelist first (``sympify``, ``parse_expr``, ``eval`` never see the text); sympy simplifies
(``0*x == 0``, ``sqrt(x)**2 == x``) and differentiates; ``sympy.lambdify`` of the tree evaluates.

Grammar (Python's, restricted; whitespace between tokens is ignored)::

    expression := product (("+" | "-") product)*
    product    := unary (("*" | "/") unary)*
    unary      := ("+" | "-") unary | power
    power      := atom (("**" | "^") unary)?
    atom       := NUMBER | NAME | FUNCTION "(" expression ("," expression)* ")" | "(" expression ")"
    NUMBER     := a finite decimal literal: 1  1.5  .5  2.  1e-3  1.0E+3 (no hex, _ or j)
    NAME       := [A-Za-z_][A-Za-z0-9_]*: a declared variable or constant, pi or e

As in Python ``-x**2 == -(x**2)``, ``2**-1 == 0.5``, ``2**3**2 == 512``; ``^`` is ``**``. The
whitelist: Expression, BinOp (Add Sub Mult Div Pow), UnaryOp (UAdd USub), Call of a name in
:data:`FUNCTIONS` (one positional argument; atan2(y, x) two), Name, Constant (a NUMBER).

Limits: :data:`MAX_LENGTH` characters, :data:`MAX_DEPTH` levels of nesting (parentheses, signs,
calls, exponents), :data:`MAX_NODES` syntax-tree nodes (a chain of + and -, or * and /, counts
once), ``|p| <= MAX_EXPONENT`` for constant exponents, a sympy tree :data:`MAX_HEIGHT` high, a
derivative of :data:`MAX_DERIVATIVE_NODES` nodes (bounded before it is built); nothing overflows.

Numbers are float64 (integers to 2**53 exact); constants and constant subtrees are computed in
float64 at parse time (``log(-1)`` is nan, ``1/0`` inf); values are nan or inf, never complex.
"""

from __future__ import annotations

import ast
import contextlib
import difflib
import functools
import itertools
import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from numbers import Real
from typing import Any

import numpy as np

MAX_LENGTH = 4000  #: Most characters in the text of an expression.
MAX_DEPTH = 16  #: Most levels of nesting: parentheses, unary signs, calls and exponents.
MAX_NODES = 2000  #: Most nodes in the syntax tree of an expression.
MAX_EXPONENT = 1024.0  #: Largest magnitude of an exponent that contains no variable.
MAX_HEIGHT = 4 * MAX_DEPTH + 8  #: Highest sympy tree (sympy recurses ~7 frames a level).
MAX_DERIVATIVE_NODES = 50_000  #: Largest derivative (nodes), bounded before sympy builds it.

_ALIASES = {"asin": "arcsin", "acos": "arccos", "atan": "arctan", "atan2": "arctan2"}
_SYMPY = {"abs": "Abs"} | {numpy: sympy for sympy, numpy in _ALIASES.items()}  # else the same
FUNCTIONS = tuple("sin cos tan exp log sqrt abs sinh cosh tanh arcsin arccos arctan".split())
FUNCTIONS += ("arctan2", *_ALIASES)  #: The names of the allowed functions, aliases included.
_NUMBER = r"(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"  # a [\w.] tail malforms it: 2x
_TOKEN = re.compile(rf"(?as)(?P<num>{_NUMBER})(?P<tail>[\w.]*)|\w+|[-+*/^,.() \t\r\n]|(?P<bad>.)")
_ALLOWED = "allowed are numbers, names, operators + - * / ** ^, parentheses, commas, whitespace"
_CHAINS = {ast.Add: "+", ast.Sub: "+", ast.Mult: "*", ast.Div: "*", ast.Pow: "**"}
_FOLD = {ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.divide}
_SIGNS = {ast.UAdd: 1, ast.USub: -1}


class ExpressionError(ValueError):
    """An invalid expression or argument; ``position``: the offending character's, or None."""

    def __init__(self, message: str, position: int | None = None):
        super().__init__(message)
        self.position = position


def _too_deep(position: int | None = None) -> ExpressionError:
    at = "" if position is None else f" at position {position}"
    msg = f"the expression is nested too deeply{at}: at most {MAX_DEPTH} levels of parentheses,"
    return ExpressionError(f"{msg} unary signs, function calls and exponents are allowed", position)


@functools.cache
def _sympy() -> Any:
    """sympy (imported on first use: ~0.25 s), a printer of text that parses back, of code."""
    import sympy
    from sympy.printing.numpy import NumPyPrinter
    from sympy.printing.str import StrPrinter

    number = {"_print_Float": lambda _, expr: repr(float(expr))}  # no integers below 2**53
    text = {"Infinity": "(1/0)", "NegativeInfinity": "(-1/0)", "NaN": "(0/0)"}
    methods = {f"_print_{name}": lambda *_, t=t: t for name, t in text.items()} | number
    methods["_print_Abs"] = lambda self, expr: f"abs({self._print(expr.args[0])})"
    settings = {"fully_qualified_modules": False, "inline": True, "user_functions": {}}
    code = type("Code", (NumPyPrinter,), number)(settings)
    return sympy, type("Text", (StrPrinter,), methods)(), code


def _num(value: Any) -> Any:
    """The sympy number of a real in float64: an Integer up to 2**53, else Float, nan, +-oo."""
    sp = _sympy()[0]
    with contextlib.suppress(OverflowError, TypeError, ValueError):  # a huge int stays one
        value = float(value)
    if not isinstance(value, float) or not math.isfinite(value):
        return sp.nan if value != value else -sp.oo if value < 0 else sp.oo
    return sp.Integer(int(value)) if value.is_integer() and abs(value) <= 2**53 else sp.Float(value)


def _normalize(tree: Any, seen: set[Any]) -> Any:
    """``tree`` in float64 numbers and whitelisted functions; ``seen`` nodes are so already."""
    sp = _sympy()[0]
    allowed = {sp.Add, sp.Mul, sp.Pow, *(getattr(sp, _SYMPY.get(n, n)) for n in FUNCTIONS)}
    rewrites = {sp.sign: lambda g: g / sp.Abs(g), sp.Heaviside: lambda g: (1 + g / sp.Abs(g)) / 2}
    rewrites |= dict.fromkeys((sp.re, sp.conjugate), lambda g: g)  # values are real (nan else):
    rewrites |= dict.fromkeys((sp.im, sp.arg), lambda g: sp.Integer(0))  # d|f| gives im, arg
    rewrites[sp.Abs] = lambda g: g if isinstance(g, sp.Abs) else None  # sympy keeps abs(abs(y))
    for _ in range(8):
        mapping, visited, stack = {}, set(), [tree]
        while stack:
            if (node := stack.pop()) in seen or node in visited or node.is_Symbol:
                continue
            visited.add(node)
            if node.is_Number or all(arg.is_Number for arg in node.args):  # 1/3, sqrt(2), I
                new = _num(node) if node.is_extended_real else sp.nan  # nan where complex
                if type(new) is not type(node) or new != node:
                    mapping[node] = new
            elif type(node) in rewrites and (new := rewrites[type(node)](node.args[0])) is not None:
                mapping[node] = new
            elif type(node) in allowed:
                stack.extend(node.args)
            else:
                raise ExpressionError(f"the expression contains {type(node).__name__}")
        if not mapping:
            seen |= visited
            return tree
        tree = tree.xreplace(mapping)
    raise ExpressionError("the numbers of the expression do not settle")  # pragma: no cover


def _measure(tree: Any, symbol: Any = None) -> tuple[int, int, int]:
    """Nodes (repeats counted), height, and a bound on the derivative's nodes; no recursion."""
    size, height, bound, stack = {}, {}, {}, [(tree, False)]
    while stack:
        node, expanded = stack.pop()
        if not expanded and node not in size:
            size[node] = 0
            stack += [(node, True), *((arg, False) for arg in node.args)]
        elif expanded:
            size[node] = n = 1 + sum(size[arg] for arg in node.args)
            height[node] = 1 + max((height[arg] for arg in node.args), default=0)
            parts = [bound[arg] for arg in node.args]
            if node == symbol or not any(parts):
                bound[node] = int(node == symbol)
            else:  # sum rule; product rule (a copy of the product a factor); chain rule
                extra = n * sum(map(bool, parts)) if node.is_Mul else 4 + 4 * n
                bound[node] = 1 + sum(parts) + (0 if node.is_Add else extra)
    return size[tree], height[tree], bound[tree]


def _build(text: str, names: Mapping[str, Any]) -> Any:
    """The sympy tree of ``text``: its characters first, then each node before its operands."""
    opened: list[int] = []
    for token in _TOKEN.finditer(text):
        i, char, msg = token.start(), token[0], ""
        if token["tail"]:  # 1j, 0x10, 1_0, 2e, 1.2.3, 2x
            msg = f"malformed number {char!r} at position {i}: numbers are decimal literals (1, "
            msg += "1.5, .5, 2., 1e-3; no hex, underscores or complex), and 2*x needs the '*'"
        elif token["num"] and math.isinf(float(char)):
            msg = f"the number {char!r} at position {i} overflows to inf"
        elif token["bad"]:
            msg = f"unexpected character {char!r} at position {i}; {_ALLOWED}"
        elif char == ")" and not opened:
            msg = f"unmatched ')' at position {i}"
        elif char == "(" and len(opened) == MAX_DEPTH:
            raise _too_deep(i)
        if msg:
            raise ExpressionError(msg, i)
        if char in "()":
            opened.append(i) if char == "(" else opened.pop()
    if opened:
        raise ExpressionError(f"no ')' to close the '(' at position {opened[-1]}", opened[-1])
    if not text.strip():
        raise ExpressionError("the expression is empty", 0)
    sp, seen, count = _sympy()[0], set(), itertools.count(1)
    source = "(" + re.sub(r"\s", " ", text).replace("^", "**") + ")"
    where = [0, *(i for i, char in enumerate(text) for _ in range(1 + (char == "^"))), len(text)]
    try:  # where[i]: the position in text of source[i]
        body = ast.parse(source, mode="eval").body
    except SyntaxError as err:
        at = where[min(max((err.offset or 1) - 1, 0), len(where) - 1)]
        msg = f"invalid syntax at position {at} ({text[at:][:10]!r})"
        if at >= len(text):
            msg = f"the expression ends at position {at} where an operand was expected"
        elif "comma" in err.msg and (gap := re.compile(r"[\w.)]\s+(?=[\w.(])").search(text, at)):
            at = gap.end()
            msg = f"unexpected {text[at:][:10]!r} at position {at}: there is no implicit "
            msg += "multiplication, write 2*x"
        raise ExpressionError(msg, at) from None
    except (RecursionError, MemoryError):
        raise _too_deep() from None

    def check(node: Any, level: int) -> int:  # counted, not too deep: its position
        at, depth = where[node.col_offset], level + isinstance(node, ast.UnaryOp)
        if next(count) > MAX_NODES:
            raise ExpressionError(f"the expression is too large: more than {MAX_NODES} nodes")
        if depth + text[:at].count("(") - text[:at].count(")") > MAX_DEPTH:
            raise _too_deep(at)
        return at

    def known(name: str, at: int, called: bool) -> str:
        if (name in FUNCTIONS) == called and (called or name in names):
            return name
        close = difflib.get_close_matches(name, FUNCTIONS if called else [*names, *FUNCTIONS])
        hint = f" (did you mean {' or '.join(map(repr, close))}?)" if close else ""
        msg = f"unknown {'function' if called else 'name'} {name!r} at position {at}{hint}"
        if name in FUNCTIONS:
            msg = f"the function {name!r} at position {at} must be called, e.g. {name}(x)"
        elif name in names:
            msg = f"{name!r} at position {at} is not a function (write {name}*(...) to multiply)"
        variables = ", ".join(k for k, v in names.items() if v.is_Symbol) or "(none)"
        constants = ", ".join(k for k, v in names.items() if not v.is_Symbol)
        msg += f"; allowed are the variables {variables}, the constants {constants} and the "
        raise ExpressionError(f"{msg}functions {', '.join(FUNCTIONS)}", at)

    def build(node: Any, level: int) -> Any:
        at, what = check(node, level), source[node.col_offset : node.end_col_offset]
        if type(getattr(node, "value", None)) in (int, float) and re.fullmatch(_NUMBER, what):
            return _num(node.value)  # a Constant (other nodes' values are nodes)
        if isinstance(node, ast.Name):
            return names[known(node.id, at, called=False)]
        elif isinstance(node, ast.UnaryOp) and type(node.op) in _SIGNS:
            return _normalize(_SIGNS[type(node.op)] * build(node.operand, level + 1), seen)
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            name = known(node.func.id, at, called=True)
            arity = getattr(np, _ALIASES.get(name, name)).nin  # the numpy ufunc's inputs
            if node.keywords or len(node.args) != arity:  # (a *starred argument is refused)
                given = "keywords" if node.keywords else len(node.args)
                msg = f"{name}() at position {at} takes {arity} argument{'s' * (arity > 1)}, not"
                raise ExpressionError(f"{msg} {given}", at)
            args = [build(arg, level) for arg in node.args]
            if all(arg.is_Number for arg in args):  # in float64, as evaluation would
                return _num(getattr(np, _ALIASES.get(name, name))(*map(float, args)))
            function = getattr(sp, _SYMPY.get(name, name))  # nan as float64 (sympy errs on some)
            return sp.nan if sp.nan in args else _normalize(function(*args), seen)
        elif isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
            base, exponent = build(node.left, level), build(node.right, level + 1)
            at = where[source.index("**", node.left.end_col_offset)]
            p = float(exponent) if exponent.is_Number else 1.0  # checked before sympy computes
            if not (math.isfinite(p) and abs(p) <= MAX_EXPONENT):
                msg = f"the exponent after '**' at position {at} is {p:g}; an exponent without"
                msg += f" variables must be a finite number with |p| <= {MAX_EXPONENT:g}"
                raise ExpressionError(msg, at)
            if not (base.is_Number and exponent.is_Number):
                return _normalize(base**exponent, seen)
            if math.isinf(value := float(np.power(float(base), p))) and base.is_finite:
                raise ExpressionError(f"the power at position {at} overflows to inf", at)
            return _num(value)
        elif isinstance(node, ast.BinOp) and type(node.op) in _CHAINS:
            return chain(node, level)
        call = " (only functions are called: there is no implicit multiplication)"
        msg = f"{type(node).__name__} {what[:20]!r} at position {at} is not allowed"
        raise ExpressionError(f"{msg}{call * isinstance(node, ast.Call)}; {_ALLOWED}", at)

    def chain(node: ast.BinOp, level: int) -> Any:  # numbers folded left to right in float64
        kind, operands, terms = _CHAINS[type(node.op)], [], []
        while isinstance(node, ast.BinOp) and _CHAINS.get(type(node.op)) == kind:
            operands, node = [(type(node.op), node.right, level), *operands], node.left
        for op, operand, inner in [(ast.Mult, node, level), *operands]:  # -a*b: Mul(-1, a, b)
            while kind == "*" and op is ast.Mult and type(getattr(operand, "op", 0)) in _SIGNS:
                check(operand, inner)
                terms.append(sp.Integer(_SIGNS[type(operand.op)]))
                operand, inner = operand.operand, inner + 1
            value = build(operand, inner)
            if terms and terms[-1].is_Number and value.is_Number:  # as float64, left to right
                terms[-1] = _num(_FOLD[op](float(terms[-1]), float(value)))
            elif op is ast.Div and value.is_Number:  # x/0 is oo*x (no zoo), as float64 divides
                terms.append(sp.oo if value == 0 else 1 / value)
            else:
                terms.append(-value if op is ast.Sub else value**-1 if op is ast.Div else value)
        return _normalize(sp.Add(*terms) if kind == "+" else sp.Mul(*terms), seen)

    with np.errstate(all="ignore"):
        return build(body, 0)


@dataclass(frozen=True, repr=False, slots=True)
class Expression:
    """Immutable, picklable; equal if ``tree`` and ``variables`` are; :func:`parse` reads str()."""

    tree: Any
    variables: tuple[str, ...]
    text: str = field(default="", compare=False)
    _function: Any = field(default=None, init=False, compare=False)  # lambdified on first use

    def __reduce__(self) -> tuple[Any, ...]:
        return (Expression, (self.tree, self.variables, self.text))

    def __str__(self) -> str:
        return _sympy()[1].doprint(self.tree)

    def __repr__(self) -> str:
        return f"Expression({str(self)!r}, variables={self.variables!r})"

    free_variables = property(lambda self: frozenset(s.name for s in self.tree.free_symbols))
    is_constant = property(lambda self: not self.free_variables, doc="Whether no variable is used.")
    size = property(lambda self: _measure(self.tree)[0], doc="Nodes of the tree, repeats too.")
    height = property(lambda self: _measure(self.tree)[1], doc="Height of the tree.")

    def __call__(self, /, **values: Any) -> np.ndarray:
        """The value for arrays or scalars of the variables (those used, and any declared ones,
        which count for the shape), broadcast, as a new float64 array; nan or inf if undefined."""
        if unknown := sorted(set(values) - set(self.variables)):
            msg = f"values given for {', '.join(unknown)}, which are not variables of "
            raise ExpressionError(f"{msg}{str(self)!r} (whose are {self.variables})")
        if missing := sorted(self.free_variables - set(values)):
            msg = f"no value given for the variable(s) {', '.join(missing)} of {str(self)!r}"
            raise ExpressionError(msg)
        arrays = {}
        for name, value in values.items():
            with contextlib.suppress(TypeError, ValueError):
                arrays[name] = np.asarray(value)
            if name not in arrays or arrays[name].dtype.kind not in "biuf":
                msg = f"the value of {name} must be real numbers, not {value!r:.40}"
                raise ExpressionError(msg)
        try:
            shape = np.broadcast_shapes(*(array.shape for array in arrays.values()))
        except ValueError as err:
            raise ExpressionError(f"the values do not broadcast together: {err}") from None
        if self._function is None:  # numpy code printed from the tree (never from the text)
            sp, _, printer = _sympy()
            symbols = [sp.Symbol(name, real=True) for name in self.variables]
            function = sp.lambdify(symbols, self.tree, "numpy", printer=printer, dummify=True)
            object.__setattr__(self, "_function", function)
        args = (np.asarray(arrays.get(name, 0.0), np.float64) for name in self.variables)
        with np.errstate(all="ignore"):
            result = np.asarray(self._function(*args))
            if np.iscomplexobj(result):  # not expected: the tree holds no complex number
                result = np.where(result.imag == 0, result.real, np.nan)
        return np.array(np.broadcast_to(result, shape), dtype=np.float64)

    def derivative(self, variable: str) -> Expression:
        """The symbolic derivative with respect to one of the declared variables."""
        if variable not in self.variables:
            msg = f"cannot differentiate with respect to {variable!r}: the variables are "
            raise ExpressionError(msg + (", ".join(self.variables) or "(none)"))
        symbol, tree, size, height = _sympy()[0].Symbol(variable, real=True), None, 0, 0
        if _measure(self.tree, symbol)[2] <= MAX_DERIVATIVE_NODES:
            with contextlib.suppress(RecursionError, TypeError, ValueError, ArithmeticError):
                size, height, _ = _measure(tree := _normalize(self.tree.diff(symbol), set()))
        if tree is None or size > MAX_DERIVATIVE_NODES or height > MAX_HEIGHT:
            msg = f"the derivative of {str(self)[:60]!r} with respect to {variable} is too large:"
            raise ExpressionError(f"{msg} over {MAX_DERIVATIVE_NODES} nodes or height {MAX_HEIGHT}")
        return Expression(tree, self.variables)


def parse(
    text: str | float, variables: Iterable[str] = (), constants: Mapping[str, float] | None = None
) -> Expression:
    """Parse ``text`` (or a bare number) into an :class:`Expression`, never executing code:
    ``variables`` stay variables (a grid's axes, say), ``constants`` are substituted. Raises
    ExpressionError for anything outside the grammar or the limits, or invalid arguments."""
    if isinstance(text, bool) or not isinstance(text, str | int | float):
        raise ExpressionError(f"an expression must be a string or a number, not {type(text)}")
    if not isinstance(text, str) and not _num(text).is_finite:
        raise ExpressionError(f"an expression given as a number must be finite, not {text}")
    if not isinstance(text, str):
        text = str(text) if isinstance(text, int) and abs(text) < 2**53 else repr(float(text))
    if len(text := str(text)) > MAX_LENGTH:
        msg = f"the expression has {len(text)} characters; at most {MAX_LENGTH} are allowed"
        raise ExpressionError(msg)
    if isinstance(variables, str | bytes) or not isinstance(variables, Iterable):
        msg = f"variables must be a sequence of names such as ('x', 'y'), not {variables!r}"
        raise ExpressionError(msg)
    if not isinstance(constants, Mapping | None):
        msg = f"constants must be a mapping of names to numbers, not {type(constants).__name__}"
        raise ExpressionError(msg)
    names: dict[str, Any] = {}  # the sympy value of each name
    declared = [("variable", name, None) for name in variables]
    for role, name, value in declared + [("constant", *c) for c in (constants or {}).items()]:
        real = isinstance(value, Real) and not isinstance(value, bool | np.bool_)
        if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z_]\w*", name, re.ASCII):
            msg = f"the {role} name {name!r} is not a name of the form [A-Za-z_][A-Za-z0-9_]*"
        elif name in FUNCTIONS or name in ("pi", "e") or name.startswith("__"):
            msg = f"the {role} name {name!r} is reserved (a function, pi, e, __)"
        elif name in names:
            msg = f"the {role} {name!r} repeats the name of a variable"
        elif role == "constant" and not real:
            msg = f"the constant {name!r} must be a real number, not {type(value).__name__}"
        elif role == "constant" and not (number := _num(value)).is_finite:
            msg = f"the constant {name!r} must be finite, not {float(number)}"
        else:
            names[name] = number if role == "constant" else _sympy()[0].Symbol(name, real=True)
            continue
        raise ExpressionError(msg)
    names |= {"pi": _num(math.pi), "e": _num(math.e)}
    try:
        tree = _build(text, names)
        if _measure(tree)[1] > MAX_HEIGHT:
            raise _too_deep()
        return Expression(tree, tuple(name for name in names if names[name].is_Symbol), text)
    except (ExpressionError, RecursionError) as err:
        failure = err if isinstance(err, ExpressionError) else _too_deep()
    raise ExpressionError(str(failure), failure.position)  # afresh: no context, cheap to pickle
