"""Safe, whitelist-based parser for the small mathematical expressions of scene files.

Scene files hold expressions such as ``initial.expression: "0.1*cos(12*theta2)"`` or the
profile ``r: "a*sin(theta2)"`` of a surface of revolution, with ``constants: {a: 40}``.
They are data, never run as Python. The text is scanned (characters, numbers,
parentheses), parsed by :func:`ast.parse` (which only builds a syntax tree) and every node
of that tree is checked against a whitelist; then a sympy expression is built from the
checked tree node by node. ``sympify``, ``parse_expr`` and ``eval``, which run code, are
never called on the text. sympy differentiates and simplifies; values come from
``sympy.lambdify`` of the built expression, i.e. from numpy code that sympy prints from
its own tree, never from the user's text.

Grammar (Python's, restricted; spaces, tabs and newlines between tokens are ignored)::

    expression := product (("+" | "-") product)*
    product    := unary (("*" | "/") unary)*
    unary      := ("+" | "-") unary | power
    power      := atom (("**" | "^") unary)?
    atom       := NUMBER | NAME | FUNCTION "(" expression ("," expression)* ")"
                | "(" expression ")"
    NUMBER     := a decimal literal: 1  1.5  .5  2.  1e-3  1.0E+3   (finite; no hex,
                  underscores or complex literals)
    NAME       := [A-Za-z_][A-Za-z0-9_]*: a declared variable, a declared constant, pi or e

As in Python, ``-x**2 == -(x**2)``, ``2**-1 == 0.5``, ``2**3**2 == 512``; ``^`` is an alias
of ``**`` (replaced by ``**`` before parsing, so it has ``**``'s precedence). The whitelist
of syntax nodes: Expression, BinOp with Add Sub Mult Div Pow, UnaryOp with UAdd USub, Call
of a function name with positional arguments, Name, Constant (an int or float written as a
NUMBER). The functions (:data:`FUNCTIONS`) take one argument, except ``atan2(y, x)`` (alias
``arctan2``): sin cos tan exp log (natural) sqrt abs sinh cosh tanh arcsin (asin) arccos
(acos) arctan (atan).

Limits, checked before anything large is built: at most :data:`MAX_LENGTH` characters,
:data:`MAX_DEPTH` levels of nesting (parentheses, unary signs, function calls, exponents),
:data:`MAX_NODES` nodes in the syntax tree (a chain of + and -, or of * and /, counting as
one), an exponent without variables must be a number p with ``|p| <= MAX_EXPONENT``, and a
literal, a power of numbers or any other number in the tree that overflows float64 is an
error. A derivative whose size, estimated before sympy builds it, exceeds
:data:`MAX_DERIVATIVE_NODES` is refused, and no tree may be higher than :data:`MAX_HEIGHT`
(sympy recurses a few frames per level).

Numbers are float64 values (integers up to 2**53 are kept exact). Constants (the declared
ones, ``pi`` and ``e``) are substituted at parse time and subtrees without variables are
computed in float64, where a domain error gives nan (``log(-1)``) and a division by zero
gives inf. sympy's own simplifications apply (``0*x == 0``, ``x - x == 0``, ``sqrt(x)**2 ==
x``). Evaluation is numpy float64 under ``np.errstate(all="ignore")``: domain errors give
nan or inf, never complex numbers or exceptions, and the caller checks finiteness.
"""

from __future__ import annotations

import ast
import difflib
import functools
import math
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from numbers import Real
from typing import Any

import numpy as np

__all__ = [
    "FUNCTIONS",
    "MAX_DEPTH",
    "MAX_DERIVATIVE_NODES",
    "MAX_EXPONENT",
    "MAX_HEIGHT",
    "MAX_LENGTH",
    "MAX_NODES",
    "Expression",
    "ExpressionError",
    "parse",
]

MAX_LENGTH = 4000
"""Most characters in the text of an expression."""
MAX_DEPTH = 16
"""Most levels of nesting: parentheses, unary signs, function calls and exponents."""
MAX_NODES = 2000
"""Most nodes in the syntax tree of an expression."""
MAX_EXPONENT = 1024.0
"""Largest magnitude of an exponent that contains no variable."""
MAX_HEIGHT = 4 * MAX_DEPTH + 8
"""Largest height of a sympy tree, parsed (at most four levels a level of nesting) or a
derivative: sympy's recursion (about seven frames a level when differentiating) then stays
far from Python's limit."""
MAX_DERIVATIVE_NODES = 50_000
"""Largest derivative, in nodes (repeated subtrees counted each time), estimated from above
(typically 2-4 times too many) before sympy builds it, and counted after: sympy takes a
few seconds for that many. The second derivatives of typical profiles have tens."""

# canonical name -> (numpy function for folding numbers, sympy name, number of arguments)
_FUNCTIONS: dict[str, tuple[Callable[..., Any], str, int]] = {
    "sin": (np.sin, "sin", 1),
    "cos": (np.cos, "cos", 1),
    "tan": (np.tan, "tan", 1),
    "exp": (np.exp, "exp", 1),
    "log": (np.log, "log", 1),
    "sqrt": (np.sqrt, "sqrt", 1),
    "abs": (np.abs, "Abs", 1),
    "sinh": (np.sinh, "sinh", 1),
    "cosh": (np.cosh, "cosh", 1),
    "tanh": (np.tanh, "tanh", 1),
    "arcsin": (np.arcsin, "asin", 1),
    "arccos": (np.arccos, "acos", 1),
    "arctan": (np.arctan, "atan", 1),
    "arctan2": (np.arctan2, "atan2", 2),
}
_ALIASES = {"asin": "arcsin", "acos": "arccos", "atan": "arctan", "atan2": "arctan2"}
FUNCTIONS: tuple[str, ...] = (
    *("sin", "cos", "tan", "exp", "log", "sqrt", "abs", "sinh", "cosh", "tanh"),
    *("arcsin", "asin", "arccos", "acos", "arctan", "atan", "atan2", "arctan2"),
)
"""The names of the allowed functions, aliases included."""

_BUILTIN_CONSTANTS = {"pi": math.pi, "e": math.e}
_FUNCTION_NAMES = frozenset(FUNCTIONS)
_RESERVED = _FUNCTION_NAMES | frozenset(_BUILTIN_CONSTANTS)
_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_NUMBER = re.compile(r"(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NUMBER_START = re.compile(r"\.?[0-9]")
_GAP = re.compile(r"[A-Za-z0-9_.)]\s+(?=[A-Za-z0-9_.(])")  # two operands side by side
_WORD_CHARACTERS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.")
_SYMBOLS = frozenset("+-*/^,. \t\r\n")
_ALLOWED_TEXT = (
    "an expression may contain only numbers, names, the operators + - * / ** ^, "
    "parentheses, commas and whitespace"
)
_CHAINS = {ast.Add: "+", ast.Sub: "+", ast.Mult: "*", ast.Div: "*", ast.Pow: "**"}
_REFUSED = {
    ast.Attribute: "attribute access ('.')",
    ast.Tuple: "a tuple (a ',' outside a function call)",
    ast.BoolOp: "'and'/'or'",
    ast.Compare: "a comparison",
    ast.IfExp: "'if ... else'",
    ast.Starred: "'*' unpacking",
}


class ExpressionError(ValueError):
    """An expression outside the grammar or the limits, or invalid arguments.

    ``position`` is the 0-based index of the offending character in the text, where there
    is one; the message names it too, together with what is allowed there.
    """

    def __init__(self, message: str, position: int | None = None):
        super().__init__(message)
        self.position = position


@functools.cache
def _sympy() -> Any:
    """sympy and the two printers, imported on first use (sympy takes ~0.6 s to import)."""
    import sympy
    from sympy.printing.numpy import NumPyPrinter
    from sympy.printing.str import StrPrinter

    class TextPrinter(StrPrinter):  # text in the grammar, parsed back to an equal tree
        def _print_Float(self, expr: Any) -> str:
            return _number_text(float(expr))

        def _print_Abs(self, expr: Any) -> str:
            return f"abs({self._print(expr.args[0])})"

        def _print_Infinity(self, expr: Any) -> str:
            return "(1/0)"

        def _print_NegativeInfinity(self, expr: Any) -> str:
            return "(-1/0)"

        def _print_NaN(self, expr: Any) -> str:
            return "(0/0)"

    class CodePrinter(NumPyPrinter):  # every digit of a float64 (sympy prints 15)
        def _print_Float(self, expr: Any) -> str:
            return repr(float(expr))

    settings = {"fully_qualified_modules": False, "inline": True, "user_functions": {}}
    return sympy, TextPrinter(), CodePrinter(settings)


def _number_text(value: float) -> str:
    if value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return repr(value)  # shortest text that reads back to the same float


def _num(value: float) -> Any:
    """The sympy number of a float64 value: an Integer up to 2**53, else a Float, nan, oo."""
    sp = _sympy()[0]
    if math.isnan(value):
        return sp.nan
    if math.isinf(value):
        return sp.oo if value > 0 else -sp.oo
    if value.is_integer() and abs(value) <= 2**53:
        return sp.Integer(int(value))
    return sp.Float(value)


def _normalize(tree: Any, seen: set[Any]) -> Any:
    """``tree`` with only float64 numbers and whitelisted functions, as the grammar prints.

    sympy's exact arithmetic makes Rationals, big Integers, Floats beyond float64's range
    and constants such as ``sqrt(2)``, ``log(2)`` or ``I``: they are replaced by their
    float64 values (nan where complex); ``sign(g)`` (from ``d abs(g)``) by ``g/abs(g)``, and
    ``re``, ``im`` (which sympy adds where it cannot tell that ``g`` is real) by ``g``, 0.
    Nodes in ``seen`` are known to be normal.
    """
    sp = _sympy()[0]
    allowed = {getattr(sp, name) for _, name, _ in _FUNCTIONS.values()}
    rewrites = {  # in real arithmetic, for d abs(g) and atan2(y, -1/0)
        sp.sign: lambda g: g / sp.Abs(g),
        sp.Heaviside: lambda g: (1 + g / sp.Abs(g)) / 2,
        sp.re: lambda g: g,
        sp.conjugate: lambda g: g,
        sp.im: lambda g: sp.Integer(0),
    }
    for _ in range(8):
        mapping, visited, stack = {}, set(), [tree]
        while stack:
            node = stack.pop()
            if node in seen or node in visited:
                continue
            visited.add(node)
            if node.is_Number:
                if node in (sp.nan, sp.oo, -sp.oo):
                    continue
                try:
                    value = float(node)
                except TypeError:  # complex infinity
                    mapping[node] = sp.nan
                    continue
                new = _num(value)  # beyond float64's range: inf or 0, as float64 computes
                if type(new) is not type(node) or new != node:
                    mapping[node] = new
            elif node.is_Symbol:
                continue
            elif all(arg.is_Number for arg in node.args):  # sqrt(2), log(2), I, zoo
                try:
                    mapping[node] = _num(float(node))
                except TypeError:  # complex
                    mapping[node] = sp.nan
            elif type(node) in rewrites:
                mapping[node] = rewrites[type(node)](node.args[0])
            elif isinstance(node, sp.Abs) and isinstance(node.args[0], sp.Abs):
                mapping[node] = node.args[0]  # sympy leaves some, abs(abs(y**3)) say
            elif not (node.is_Add or node.is_Mul or node.is_Pow or type(node) in allowed):
                raise ExpressionError(f"the expression contains {type(node).__name__}")
            else:
                stack.extend(node.args)
        if not mapping:
            seen |= visited
            return tree
        tree = tree.xreplace(mapping)
    raise ExpressionError(f"the numbers of {_shortened(str(tree))!r} do not settle")


def _postorder(tree: Any) -> list[Any]:
    """Each distinct node of a sympy tree once, children before parents, without recursion."""
    order, seen, stack = [], set(), [(tree, False)]
    while stack:
        node, expanded = stack.pop()
        if expanded:
            order.append(node)
        elif node not in seen:
            seen.add(node)
            stack.append((node, True))
            stack.extend((arg, False) for arg in node.args)
    return order


def _measure(tree: Any) -> tuple[int, int]:
    """Nodes (repeated subtrees counted each time) and height of a sympy tree."""
    size: dict[Any, int] = {}
    height: dict[Any, int] = {}
    for node in _postorder(tree):
        size[node] = 1 + sum(size[arg] for arg in node.args)
        height[node] = 1 + max((height[arg] for arg in node.args), default=0)
    return size[tree], height[tree]


def _derivative_bound(tree: Any, symbol: Any) -> int:
    """An estimate from above of the nodes of d tree / d symbol, before sympy builds it."""
    size: dict[Any, int] = {}
    bound: dict[Any, int] = {}
    for node in _postorder(tree):
        size[node] = n = 1 + sum(size[arg] for arg in node.args)
        parts = [bound[arg] for arg in node.args]
        if node == symbol or not any(parts):
            bound[node] = int(node == symbol)
        elif node.is_Add:
            bound[node] = 1 + sum(parts)
        elif node.is_Mul:  # product rule: a copy of the product for each factor
            bound[node] = 1 + sum(n + part for part in parts if part)
        else:  # a power or a function: the chain rule, f'(g) a few times g's size
            bound[node] = 5 + 4 * n + sum(parts)
    return bound[tree]


class _Builder:
    """The sympy expression of a checked syntax tree (recursion bounded by MAX_DEPTH)."""

    def __init__(self, source: str, where: list[int], names: Mapping[str, Any]):
        self.source, self.where, self.names = source, where, names
        self.seen: set[Any] = set()

    def build(self, node: ast.expr) -> Any:
        sp = _sympy()[0]
        if isinstance(node, ast.Constant):
            return _num(float(self.source[node.col_offset : node.end_col_offset]))
        if isinstance(node, ast.Name):
            return self.names[node.id]
        if isinstance(node, ast.UnaryOp):
            operand = self.build(node.operand)
            return operand if isinstance(node.op, ast.UAdd) else self.normal(-operand)
        if isinstance(node, ast.Call):
            name = _ALIASES.get(node.func.id, node.func.id)  # type: ignore[attr-defined]
            function, sympy_name, _ = _FUNCTIONS[name]
            args = [self.build(arg) for arg in node.args]
            if any(arg is sp.nan for arg in args):  # as in float64, and sympy errs on some
                return sp.nan
            if all(arg.is_Number for arg in args):
                with np.errstate(all="ignore"):
                    return _num(float(function(*(float(arg) for arg in args))))
            return self.normal(getattr(sp, sympy_name)(*args))
        assert isinstance(node, ast.BinOp)
        if isinstance(node.op, ast.Pow):
            return self.power(self.build(node.left), self.build(node.right), node)
        chain = _CHAINS[type(node.op)]
        operands = []  # the left-nested chain a op b op c, flattened without recursion
        while isinstance(node, ast.BinOp) and _CHAINS[type(node.op)] == chain:
            operands.append((node.op, node.right))
            node = node.left
        operands.append((None, node))
        terms = []
        for op, operand in reversed(operands):
            # -a*b as Mul(-1, a, b), as printed, not (-a)*b with -a distributed
            while chain == "*" and not isinstance(op, ast.Div) and isinstance(operand, ast.UnaryOp):
                terms.append(sp.Integer(-1 if isinstance(operand.op, ast.USub) else 1))
                operand = operand.operand
            value = self.build(operand)
            if isinstance(op, ast.Sub):
                value = -value
            elif isinstance(op, ast.Div):
                value = (sp.oo if value == 0 else 1 / value) if value.is_Number else value**-1
            terms.append(value)
        return self.normal(sp.Add(*terms) if chain == "+" else sp.Mul(*terms))

    def power(self, base: Any, exponent: Any, node: ast.BinOp) -> Any:
        position = self.where[self.source.index("**", node.left.end_col_offset or 0)]
        if exponent.is_Number:
            p = float(exponent)
            if not (math.isfinite(p) and abs(p) <= MAX_EXPONENT):
                msg = (
                    f"the exponent after '**' at position {position} is {p:g}; an exponent "
                    f"without variables must be a finite number with |p| <= {MAX_EXPONENT:g}"
                )
                raise ExpressionError(msg, position)
            if base.is_Number:
                with np.errstate(all="ignore"):
                    value = float(np.power(float(base), p))
                if math.isinf(value) and math.isfinite(float(base)):
                    msg = f"the power at position {position} overflows to inf"
                    raise ExpressionError(msg, position)
                return _num(value)
        return self.normal(base**exponent)

    def normal(self, tree: Any) -> Any:
        return _normalize(tree, self.seen)


def _scan(text: str) -> list[int]:
    """Check characters, numbers and parentheses, which ``ast.parse`` accepts more of.

    Returns the number of parentheses open before each character (and at the end).
    """
    opened: list[int] = []
    depth = [0] * (len(text) + 1)
    i, n = 0, len(text)
    while i < n:
        char = text[i]
        start = i
        if char.isascii() and (char.isalpha() or char == "_"):
            i = _IDENTIFIER.match(text, i).end()  # type: ignore[union-attr]
        elif _NUMBER_START.match(text, i):
            i = _NUMBER.match(text, i).end()  # type: ignore[union-attr]
            if i < n and text[i] in _WORD_CHARACTERS:  # 1j, 0x10, 1_0, 2e, 1.2.3, 2x
                while i < n and text[i] in _WORD_CHARACTERS:
                    i += 1
                msg = (
                    f"malformed number {text[start:i]!r} at position {start}: numbers are "
                    "decimal literals such as 1, 1.5, .5, 2., 1e-3 (no hex, underscores or "
                    "complex literals); write a product with '*', e.g. 2*x"
                )
                raise ExpressionError(msg, start)
            if math.isinf(float(text[start:i])):  # a checked decimal literal
                msg = f"the number {text[start:i]!r} at position {start} overflows to inf"
                raise ExpressionError(msg, start)
        elif char == "(":
            opened.append(i)
            i += 1
            if len(opened) > MAX_DEPTH:
                raise ExpressionError(_too_deep(start), start)
        elif char == ")":
            if not opened:
                raise ExpressionError(f"unmatched ')' at position {i}", i)
            opened.pop()
            i += 1
        elif char in _SYMBOLS:
            i += 1
        else:
            msg = f"unexpected character {char!r} at position {i}; {_ALLOWED_TEXT}"
            raise ExpressionError(msg, i)
        depth[start:i] = [len(opened) - (char == "(")] * (i - start)
    if opened:
        msg = f"expected ')' to close the '(' at position {opened[-1]}, found the end"
        raise ExpressionError(msg, opened[-1])
    return depth


def _too_deep(position: int | None) -> str:
    where = f" at position {position}" if position is not None else ""
    return (
        f"the expression is nested too deeply{where}: at most {MAX_DEPTH} levels of "
        "parentheses, unary signs, function calls and exponents are allowed"
    )


def _syntax_tree(text: str, names: Mapping[str, Any]) -> tuple[ast.Expression, str, list[int]]:
    """The checked syntax tree of ``text``, its source and each source index's position."""
    depth = _scan(text)
    if not text.strip():
        raise ExpressionError("the expression is empty", 0)
    # one line in parentheses (which allow leading spaces), "^" as "**"
    source = "(" + re.sub(r"\s", " ", text).replace("^", "**") + ")"
    where = [0]
    for i, char in enumerate(text):
        where.extend((i, i) if char == "^" else (i,))
    where.append(len(text))
    try:
        tree = ast.parse(source, mode="eval")
    except SyntaxError as err:
        position = where[min(max((err.offset or 1) - 1, 0), len(where) - 1)]
        if position >= len(text):
            msg = (
                f"the expression ends at position {len(text)} where a number, a name, a "
                "function call or '(' was expected"
            )
        elif "comma" in err.msg and (gap := _GAP.search(text, position)):  # "2 x"
            position = gap.end()
            msg = (
                f"unexpected {text[position:][:10]!r} at position {position}: there is no "
                "implicit multiplication, write 2*x"
            )
        else:
            msg = f"invalid syntax at position {position} ({text[position:][:10]!r})"
        raise ExpressionError(msg, position) from None
    except (RecursionError, MemoryError):
        raise ExpressionError(_too_deep(None)) from None
    count = 0
    stack: list[tuple[ast.AST, int, bool]] = [(tree.body, 0, False)]
    while stack:
        node, level, continues_chain = stack.pop()
        position = where[getattr(node, "col_offset", 0)]
        count += not continues_chain
        if count > MAX_NODES:
            raise ExpressionError(f"the expression is too large: more than {MAX_NODES} nodes")
        if level + depth[position] + isinstance(node, ast.UnaryOp) > MAX_DEPTH:
            raise ExpressionError(_too_deep(position), position)
        if isinstance(node, ast.BinOp) and type(node.op) in _CHAINS:
            chain = _CHAINS[type(node.op)]
            left_chain = isinstance(node.left, ast.BinOp) and _CHAINS.get(type(node.left.op))
            stack.append((node.right, level + (chain == "**"), False))
            stack.append((node.left, level, chain != "**" and left_chain == chain))
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.UAdd | ast.USub):
            stack.append((node.operand, level + 1, False))
        elif isinstance(node, ast.Call) and _check_call(node, position, names):
            stack.extend((arg, level, False) for arg in node.args)
        elif isinstance(node, ast.Name):
            _check_name_use(node.id, position, names, called=False)
        elif isinstance(node, ast.Constant) and type(node.value) in (int, float):
            segment = source[node.col_offset : node.end_col_offset]
            if not _NUMBER.fullmatch(segment):  # _scan refused these already
                raise ExpressionError(f"malformed number {segment!r} at position {position}")
        else:
            segment = source[node.col_offset : node.end_col_offset]
            what = _REFUSED.get(type(node), f"{segment[:20]!r}")
            if isinstance(node, ast.BinOp | ast.UnaryOp):
                what = f"the operator {type(node.op).__name__}"
            msg = f"{what} at position {position} is not allowed; {_ALLOWED_TEXT}"
            raise ExpressionError(msg, position)
    return tree, source, where


def _check_call(node: ast.Call, position: int, names: Mapping[str, Any]) -> bool:
    if not isinstance(node.func, ast.Name):
        msg = (
            f"only functions can be called, at position {position}: the functions are "
            f"{', '.join(FUNCTIONS)} (there is no implicit multiplication: write x*(...))"
        )
        raise ExpressionError(msg, position)
    _check_name_use(node.func.id, position, names, called=True)
    if node.keywords or any(isinstance(arg, ast.Starred) for arg in node.args):
        msg = f"{node.func.id}() at position {position} takes positional arguments only"
        raise ExpressionError(msg, position)
    arity = _FUNCTIONS[_ALIASES.get(node.func.id, node.func.id)][2]
    if len(node.args) != arity:
        s = "s" if arity > 1 else ""
        msg = f"{node.func.id}() at position {position} takes {arity} argument{s}, not "
        raise ExpressionError(msg + str(len(node.args)), position)
    return True


def _check_name_use(name: str, position: int, names: Mapping[str, Any], called: bool) -> None:
    if name in _FUNCTION_NAMES:
        if called:
            return
        msg = (
            f"the function {name!r} at position {position} must be called with its "
            f"arguments in parentheses, e.g. {name}(x)"
        )
        raise ExpressionError(msg, position)
    if name in names and called:
        msg = (
            f"{name!r} at position {position} is not a function; the functions are "
            f"{', '.join(FUNCTIONS)} (there is no implicit multiplication: write {name}*(...))"
        )
        raise ExpressionError(msg, position)
    if name in names:
        return
    what, choices = ("function", list(FUNCTIONS)) if called else ("name", [*names, *FUNCTIONS])
    close = difflib.get_close_matches(name, choices, n=3)
    hint = f" (did you mean {' or '.join(map(repr, close))}?)" if close else ""
    variables = [key for key, value in names.items() if value.is_Symbol]
    constants = [key for key, value in names.items() if not value.is_Symbol]
    msg = (
        f"unknown {what} {name!r} at position {position}{hint}; allowed are the variables "
        f"{_listing(variables)}, the constants {_listing(constants)} and the functions "
        f"{', '.join(FUNCTIONS)}"
    )
    raise ExpressionError(msg, position)


def _shortened(text: str, length: int = 60) -> str:
    return text if len(text) <= length else text[: length - 3] + "..."


def _listing(names: Sequence[str]) -> str:
    return ", ".join(names) if names else "(none)"


class Expression:
    """A parsed expression: immutable, hashable and picklable.

    ``tree`` is the sympy expression. Equal expressions have equal trees and the same
    declared ``variables``; ``text`` (the original text) does not take part. ``str()``
    gives a canonical text that :func:`parse` reads back to an equal expression.
    """

    __slots__ = ("_function", "free_variables", "text", "tree", "variables")
    tree: Any
    variables: tuple[str, ...]
    text: str
    free_variables: frozenset[str]
    """The variables the expression actually uses."""

    def __init__(self, tree: Any, variables: Iterable[str], text: str = ""):
        free = frozenset(symbol.name for symbol in tree.free_symbols)
        values = (None, free, text, tree, tuple(variables))
        for name, value in zip(self.__slots__, values, strict=True):
            object.__setattr__(self, name, value)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"an Expression is immutable (cannot set {name!r})")

    def __reduce__(self) -> tuple[Any, ...]:
        return (Expression, (self.tree, self.variables, self.text))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Expression):
            return NotImplemented
        return self.variables == other.variables and self.tree == other.tree

    def __hash__(self) -> int:
        return hash((self.tree, self.variables))

    def __str__(self) -> str:
        return _sympy()[1].doprint(self.tree)

    def __repr__(self) -> str:
        return f"Expression({str(self)!r}, variables={self.variables!r})"

    @property
    def is_constant(self) -> bool:
        """Whether the expression uses no variable."""
        return not self.free_variables

    @property
    def size(self) -> int:
        """Nodes of the tree, repeated subtrees counted each time."""
        return _measure(self.tree)[0]

    @property
    def height(self) -> int:
        """Height of the tree."""
        return _measure(self.tree)[1]

    def __call__(self, /, **values: Any) -> np.ndarray:
        """The value for arrays or scalars of the variables, broadcast, as float64.

        Every variable the expression uses needs a value; declared variables it does not
        use may be given too, and count for the broadcast shape of the result (a constant
        expression gives an array of that shape, 0-d without values). The result is a new
        array; domain errors give nan or inf (the caller checks finiteness).
        """
        unknown = sorted(set(values) - set(self.variables))
        if unknown:
            msg = (
                f"values given for {', '.join(unknown)}, which are not variables of "
                f"{str(self)!r}; its variables are {_listing(self.variables)}"
            )
            raise ExpressionError(msg)
        missing = sorted(self.free_variables - set(values))
        if missing:
            msg = f"no value given for the variable(s) {', '.join(missing)} of {str(self)!r}"
            raise ExpressionError(msg)
        arrays = {}
        for name, value in values.items():
            try:
                array = np.asarray(value)
            except (TypeError, ValueError) as err:
                raise ExpressionError(f"the value of {name} is not an array: {err}") from None
            if array.dtype.kind not in "biuf":
                msg = f"the value of {name} must be real numbers, not of dtype {array.dtype}"
                raise ExpressionError(msg)
            arrays[name] = array.astype(np.float64, copy=False)
        try:
            shape = np.broadcast_shapes(*(array.shape for array in arrays.values()))
        except ValueError as err:
            raise ExpressionError(f"the values do not broadcast together: {err}") from None
        if self._function is None:
            sp, _, printer = _sympy()
            symbols = [_symbol(name) for name in self.variables]
            function = sp.lambdify(symbols, self.tree, "numpy", printer=printer, dummify=True)
            object.__setattr__(self, "_function", function)
        with np.errstate(all="ignore"):
            result = np.asarray(self._function(*(arrays.get(n, 0.0) for n in self.variables)))
        if np.iscomplexobj(result):  # not expected: the tree holds no complex numbers
            result = np.where(result.imag == 0, result.real, np.nan)
        return np.array(np.broadcast_to(result, shape), dtype=np.float64)

    def derivative(self, variable: str) -> Expression:
        """The symbolic derivative with respect to one of the declared variables."""
        if variable not in self.variables:
            msg = (
                f"cannot differentiate with respect to {variable!r}: the variables are "
                f"{_listing(self.variables)}"
            )
            raise ExpressionError(msg)
        symbol, tree = _symbol(variable), None
        if _derivative_bound(self.tree, symbol) <= MAX_DERIVATIVE_NODES:
            try:
                tree = _normalize(self.tree.diff(symbol), set())
                size, height = _measure(tree)
            except (RecursionError, TypeError, ValueError, ArithmeticError):  # sympy's limits
                tree = None
        if tree is None or size > MAX_DERIVATIVE_NODES or height > MAX_HEIGHT:
            msg = (
                f"the derivative of {_shortened(str(self))!r} with respect to {variable} is "
                f"too large: a derivative may have at most {MAX_DERIVATIVE_NODES} nodes "
                f"(repeated subtrees counted each time) and height {MAX_HEIGHT}"
            )
            raise ExpressionError(msg)
        return Expression(tree, self.variables)


@functools.cache
def _symbol(name: str) -> Any:
    return _sympy()[0].Symbol(name, real=True)


def _source_text(text: object) -> str:
    """The text of an expression given as a string or a bare number."""
    if isinstance(text, str):
        source = str(text)
    elif isinstance(text, bool) or not isinstance(text, int | float):
        msg = f"an expression must be a string or a number, not {type(text).__name__}"
        raise ExpressionError(msg)
    else:
        try:
            value = float(text)
        except OverflowError:
            raise ExpressionError("the number overflows to inf") from None
        if not math.isfinite(value):
            raise ExpressionError(f"an expression given as a number must be finite, not {value}")
        source = str(text) if isinstance(text, int) and abs(text) < 2**53 else repr(value)
    if len(source) > MAX_LENGTH:
        msg = f"the expression has {len(source)} characters; at most {MAX_LENGTH} are allowed"
        raise ExpressionError(msg)
    return source


def _check_name(name: object, role: str) -> str:
    if not isinstance(name, str) or not _IDENTIFIER.fullmatch(name):
        msg = f"the {role} name {name!r} is not a name of the form [A-Za-z_][A-Za-z0-9_]*"
        raise ExpressionError(msg)
    if name in _RESERVED or name.startswith("__"):
        msg = f"the {role} name {name!r} is reserved (a function, pi, e or a __name)"
        raise ExpressionError(msg)
    return str(name)


def _check_variables(variables: Iterable[str]) -> tuple[str, ...]:
    if isinstance(variables, str | bytes):
        msg = f"variables must be a sequence of names such as ('x', 'y'), not {variables!r}"
        raise ExpressionError(msg)
    try:
        names = tuple(_check_name(name, "variable") for name in variables)
    except TypeError:
        msg = f"variables must be a sequence of names, not {type(variables).__name__}"
        raise ExpressionError(msg) from None
    if len(set(names)) != len(names):
        raise ExpressionError(f"the variables {names!r} repeat a name")
    return names


def _check_constants(
    constants: Mapping[str, float] | None, variables: tuple[str, ...]
) -> dict[str, float]:
    if constants is None:
        return {}
    if not isinstance(constants, Mapping):
        msg = f"constants must be a mapping of names to numbers, not {type(constants).__name__}"
        raise ExpressionError(msg)
    checked = {}
    for key, value in constants.items():
        name = _check_name(key, "constant")
        if name in variables:
            raise ExpressionError(f"the constant {name!r} has the name of a variable")
        if isinstance(value, bool | np.bool_) or not isinstance(value, Real):
            msg = f"the constant {name!r} must be a real number, not {type(value).__name__}"
            raise ExpressionError(msg)
        try:
            number = float(value)
        except (OverflowError, TypeError, ValueError):  # a huge int, say
            number = math.inf
        if not math.isfinite(number):
            raise ExpressionError(f"the constant {name!r} must be finite, not {number}")
        checked[name] = number
    return checked


def parse(
    text: str | float,
    variables: Iterable[str] = (),
    constants: Mapping[str, float] | None = None,
) -> Expression:
    """Parse ``text`` (or a bare number) into an :class:`Expression`, never executing code.

    Args:
        text: the expression, in the grammar of the module docstring.
        variables: the names that stay variables, e.g. a grid's axes ``("theta1", "theta2")``.
        constants: values of further names, substituted at parse time.

    Raises:
        ExpressionError: for anything outside the grammar or the limits, and for invalid
            ``variables`` or ``constants``.
    """
    source = _source_text(text)
    variables = _check_variables(variables)
    values = {**_check_constants(constants, variables), **_BUILTIN_CONSTANTS}
    names = {name: _symbol(name) for name in variables}
    names.update((name, _num(value)) for name, value in values.items())
    try:
        tree, python, where = _syntax_tree(source, names)
        expression = _Builder(python, where, names).build(tree.body)
        if _measure(expression)[1] > MAX_HEIGHT:
            raise ExpressionError(_too_deep(None))
    except RecursionError:
        failure = ExpressionError(_too_deep(None))
    except ExpressionError as err:
        failure = err
    else:
        return Expression(expression, variables, source)
    # raised afresh, outside the handler: a shallow traceback and no context, so that the
    # error pickles cheaply across processes (dask's workers pickle tracebacks too)
    raise ExpressionError(str(failure), failure.position)
