"""Safe parser for the small mathematical expressions of scene files, on ``ast`` and sympy.

Scene files hold expressions such as ``initial.expression: "0.1*cos(12*theta2)"`` or the
profile ``r: "a*sin(theta2)"`` (with ``constants: {a: 40}``). They are data, never run as
Python: the text is scanned (characters, decimal numbers, parentheses), parsed by
``ast.parse`` (which builds a syntax tree and runs nothing), every node is checked against a
whitelist, and a sympy expression is built from the checked tree node by node. ``sympify``,
``parse_expr`` and ``eval`` never see the text. sympy differentiates and simplifies; values
come from ``sympy.lambdify`` of the built tree (numpy code that sympy prints from its tree).

Grammar (Python's, restricted; whitespace between tokens is ignored)::

    expression := product (("+" | "-") product)*
    product    := unary (("*" | "/") unary)*
    unary      := ("+" | "-") unary | power
    power      := atom (("**" | "^") unary)?
    atom       := NUMBER | NAME | FUNCTION "(" expression ("," expression)* ")"
                | "(" expression ")"
    NUMBER     := a decimal literal: 1  1.5  .5  2.  1e-3  1.0E+3  (finite; no hex,
                  underscores or complex literals)
    NAME       := [A-Za-z_][A-Za-z0-9_]*: a declared variable or constant, pi or e

As in Python ``-x**2 == -(x**2)``, ``2**-1 == 0.5``, ``2**3**2 == 512``; ``^`` is replaced by
``**`` before parsing. The whitelist: Expression, BinOp (Add Sub Mult Div Pow), UnaryOp (UAdd
USub), Call of a function name with positional arguments, Name, Constant (an int or float
written as a NUMBER). The functions (:data:`FUNCTIONS`) take one argument, but atan2(y, x).

Limits: :data:`MAX_LENGTH` characters, :data:`MAX_DEPTH` levels of nesting (parentheses, unary
signs, calls, exponents), :data:`MAX_NODES` syntax-tree nodes (a chain of + and -, or * and /,
counts once), ``|p| <= MAX_EXPONENT`` for exponents without variables; a literal or a power of
numbers that overflows is an error, as is a derivative larger than
:data:`MAX_DERIVATIVE_NODES` (estimated before sympy builds it) or a tree higher than
:data:`MAX_HEIGHT`. No input hangs the parser or sympy.

Semantics: numbers are float64 (integers up to 2**53 exact); constants are substituted and
constant subtrees computed in float64 at parse time (``log(-1)`` gives nan, ``1/0`` inf);
sympy's simplifications apply (``0*x == 0``, ``sqrt(x)**2 == x``). Values are numpy float64
under ``np.errstate(all="ignore")``: nan or inf, never complex numbers or exceptions.
"""

from __future__ import annotations

import ast
import difflib
import functools
import math
import re
from collections.abc import Iterable, Mapping
from numbers import Real
from typing import Any

import numpy as np

MAX_LENGTH = 4000
"""Most characters in the text of an expression."""
MAX_DEPTH = 16
"""Most levels of nesting: parentheses, unary signs, function calls and exponents."""
MAX_NODES = 2000
"""Most nodes in the syntax tree of an expression."""
MAX_EXPONENT = 1024.0
"""Largest magnitude of an exponent that contains no variable."""
MAX_HEIGHT = 4 * MAX_DEPTH + 8
"""Largest height of a sympy tree (parsed: at most four a level of nesting): sympy recurses
about seven frames a level, which stays far from Python's limit."""
MAX_DERIVATIVE_NODES = 50_000
"""Largest derivative, in nodes (repeated subtrees counted each time), estimated from above
(2-4 times too many) before sympy builds it and counted after; sympy takes seconds for that
many. The second derivatives of typical profiles have tens."""

_NAMES = "sin cos tan exp log sqrt abs sinh cosh tanh arcsin arccos arctan arctan2".split()
_SYMPY_NAMES = "sin cos tan exp log sqrt Abs sinh cosh tanh asin acos atan atan2".split()
_FUNCTIONS = {name: (getattr(np, name), sp) for name, sp in zip(_NAMES, _SYMPY_NAMES, strict=True)}
_ALIASES = {"asin": "arcsin", "acos": "arccos", "atan": "arctan", "atan2": "arctan2"}
FUNCTIONS: tuple[str, ...] = (*_NAMES[:11], "asin", "arccos", "acos", "arctan", "atan")
FUNCTIONS += ("atan2", "arctan2")
"""The names of the allowed functions, aliases included."""
_CONSTANTS = {"pi": math.pi, "e": math.e}
_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_NUMBER = re.compile(r"(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NUMBER_START = re.compile(r"\.?[0-9]")
_GAP = re.compile(r"[A-Za-z0-9_.)]\s+(?=[A-Za-z0-9_.(])")  # two operands side by side
_WORD = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.")
_ALLOWED = (
    "an expression may contain only numbers, names, the operators + - * / ** ^, "
    "parentheses, commas and whitespace"
)
_CHAINS = {ast.Add: "+", ast.Sub: "+", ast.Mult: "*", ast.Div: "*", ast.Pow: "**"}
_FOLD = {ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.divide}
_FOLD[type(None)] = np.multiply  # a sign pulled out of a product, then its first factor


class ExpressionError(ValueError):
    """An expression outside the grammar or the limits, or invalid arguments; ``position``
    is the index of the offending character in the text where there is one."""

    def __init__(self, message: str, position: int | None = None):
        super().__init__(message)
        self.position = position


@functools.cache
def _sympy() -> Any:
    """sympy and its two printers, imported on first use (which costs ~0.25 s)."""
    import sympy
    from sympy.printing.numpy import NumPyPrinter
    from sympy.printing.str import StrPrinter

    class TextPrinter(StrPrinter):  # text in the grammar that parses back to an equal tree
        def _print_Float(self, expr: Any) -> str:
            value = float(expr)
            return str(int(value)) if value.is_integer() and abs(value) < 1e15 else repr(value)

        def _print_Abs(self, expr: Any) -> str:
            return f"abs({self._print(expr.args[0])})"

    for name, text in (("Infinity", "(1/0)"), ("NegativeInfinity", "(-1/0)"), ("NaN", "(0/0)")):
        setattr(TextPrinter, f"_print_{name}", lambda self, expr, text=text: text)

    class CodePrinter(NumPyPrinter):  # every digit of a float64 (sympy prints 15)
        def _print_Float(self, expr: Any) -> str:
            return repr(float(expr))

    settings = {"fully_qualified_modules": False, "inline": True, "user_functions": {}}
    return sympy, TextPrinter(), CodePrinter(settings)


def _num(value: float) -> Any:
    """The sympy number of a float64: an Integer up to 2**53, else a Float, nan or +-oo."""
    sp = _sympy()[0]
    if not math.isfinite(value):
        return sp.nan if math.isnan(value) else sp.oo if value > 0 else -sp.oo
    return sp.Integer(int(value)) if value.is_integer() and abs(value) <= 2**53 else sp.Float(value)


def _normalize(tree: Any, seen: set[Any]) -> Any:
    """``tree`` with float64 numbers and whitelisted functions only, as the grammar prints.

    sympy's exact arithmetic makes Rationals, big Integers, Floats beyond float64's range and
    constants such as sqrt(2), log(2) or I: each becomes its float64 value (nan if complex,
    0 or inf beyond the range). sign(g) (of d abs(g)) becomes g/abs(g), Heaviside (atan2(y,
    -1/0)) likewise, and re(g), im(g), conjugate(g) (where sympy cannot tell g is real) g, 0,
    g. Nodes in ``seen`` are normal already.
    """
    sp = _sympy()[0]
    allowed = {sp.Add, sp.Mul, sp.Pow, *(getattr(sp, name) for _, name in _FUNCTIONS.values())}
    rewrites = {
        sp.sign: lambda g: g / sp.Abs(g),
        sp.Heaviside: lambda g: (1 + g / sp.Abs(g)) / 2,
        sp.re: lambda g: g,
        sp.conjugate: lambda g: g,
        sp.im: lambda g: sp.Integer(0),
        sp.Abs: lambda g: g if isinstance(g, sp.Abs) else None,  # sympy leaves abs(abs(y))
    }
    for _ in range(8):
        mapping, visited, stack = {}, set(), [tree]
        while stack:
            node = stack.pop()
            if node in seen or node in visited or node.is_Symbol:
                continue
            visited.add(node)
            if node.is_Number or all(arg.is_Number for arg in node.args):  # 1/3, sqrt(2), I
                try:
                    new = _num(float(node))
                except TypeError:  # complex
                    new = sp.nan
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
    """Nodes (repeated subtrees counted each time) and height of a sympy tree, and an
    estimate from above of the nodes of its derivative by ``symbol``; without recursion."""
    size, height, bound, stack = {}, {}, {}, [(tree, False)]
    while stack:
        node, expanded = stack.pop()
        if not expanded and node not in size:
            size[node] = 0
            stack.append((node, True))
            stack.extend((arg, False) for arg in node.args)
        elif expanded:
            size[node] = n = 1 + sum(size[arg] for arg in node.args)
            height[node] = 1 + max((height[arg] for arg in node.args), default=0)
            parts = [bound[arg] for arg in node.args]
            if node == symbol or not any(parts):
                bound[node] = int(node == symbol)
            elif node.is_Add:
                bound[node] = 1 + sum(parts)
            elif node.is_Mul:  # product rule: a copy of the product for each factor
                bound[node] = 1 + sum(n + part for part in parts if part)
            else:  # chain rule: f'(g) a few times g
                bound[node] = 5 + 4 * n + sum(parts)
    return size[tree], height[tree], bound[tree]


def _too_deep(position: int | None = None) -> str:
    where = "" if position is None else f" at position {position}"
    return (
        f"the expression is nested too deeply{where}: at most {MAX_DEPTH} levels of "
        "parentheses, unary signs, function calls and exponents are allowed"
    )


def _scan(text: str) -> list[int]:
    """Check characters, numbers and parentheses (``ast.parse`` accepts more of each) and
    return the number of parentheses open at each character."""
    opened: list[int] = []
    depth = [0] * (len(text) + 1)
    i, n = 0, len(text)
    while i < n:
        char, start = text[i], i
        if char.isascii() and (char.isalpha() or char == "_"):
            i = _IDENTIFIER.match(text, i).end()  # type: ignore[union-attr]
        elif _NUMBER_START.match(text, i):
            i = _NUMBER.match(text, i).end()  # type: ignore[union-attr]
            if i < n and text[i] in _WORD:  # 1j, 0x10, 1_0, 2e, 1.2.3, 2x
                while i < n and text[i] in _WORD:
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
        elif char == "(" and len(opened) == MAX_DEPTH:
            raise ExpressionError(_too_deep(i), i)
        elif char in "()":
            if char == ")" and not opened:
                raise ExpressionError(f"unmatched ')' at position {i}", i)
            opened.append(i) if char == "(" else opened.pop()
            i += 1
        elif char in "+-*/^,. \t\r\n":
            i += 1
        else:
            raise ExpressionError(f"unexpected character {char!r} at position {i}; {_ALLOWED}", i)
        depth[start:i] = [len(opened) - (char == "(")] * (i - start)
    if opened:
        msg = f"expected ')' to close the '(' at position {opened[-1]}, found the end"
        raise ExpressionError(msg, opened[-1])
    return depth


def _syntax_tree(text: str, names: Mapping[str, Any]) -> tuple[ast.expr, str, list[int]]:
    """The checked syntax tree of ``text``, its Python source, and the position in ``text``
    of each index of the source (which is in parentheses and has ** for ^)."""
    depth = _scan(text)
    if not text.strip():
        raise ExpressionError("the expression is empty", 0)
    source = "(" + re.sub(r"\s", " ", text).replace("^", "**") + ")"
    where = [0, *(i for i, char in enumerate(text) for _ in range(1 + (char == "^"))), len(text)]
    try:
        body = ast.parse(source, mode="eval").body
    except SyntaxError as err:
        position = where[min(max((err.offset or 1) - 1, 0), len(where) - 1)]
        msg = f"invalid syntax at position {position} ({text[position:][:10]!r})"
        if position >= len(text):
            msg = f"the expression ends at position {position} where an operand was expected"
        elif "comma" in err.msg and (gap := _GAP.search(text, position)):  # "2 x"
            position = gap.end()
            msg = f"unexpected {text[position:][:10]!r} at position {position}: there is no "
            msg += "implicit multiplication, write 2*x"
        raise ExpressionError(msg, position) from None
    except (RecursionError, MemoryError):
        raise ExpressionError(_too_deep()) from None
    count, stack = 0, [(body, 0, False)]
    while stack:  # depth first, left to right
        node, level, in_chain = stack.pop()
        position = where[getattr(node, "col_offset", 0)]
        count += not in_chain  # the left operand of a + b + c is part of the chain
        if count > MAX_NODES:
            raise ExpressionError(f"the expression is too large: more than {MAX_NODES} nodes")
        if level + depth[position] + isinstance(node, ast.UnaryOp) > MAX_DEPTH:
            raise ExpressionError(_too_deep(position), position)
        if isinstance(node, ast.BinOp) and type(node.op) in _CHAINS:
            chain = _CHAINS[type(node.op)]
            left = isinstance(node.left, ast.BinOp) and _CHAINS.get(type(node.left.op)) == chain
            stack += [(node.right, level + (chain == "**"), False), (node.left, level, left)]
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.UAdd | ast.USub):
            stack.append((node.operand, level + 1, False))
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            _check_name(node.func.id, position, names, called=True)
            if node.keywords or any(isinstance(arg, ast.Starred) for arg in node.args):
                msg = f"{node.func.id}() at position {position} takes positional arguments"
                raise ExpressionError(msg, position)
            arity = 1 + (_ALIASES.get(node.func.id, node.func.id) == "arctan2")
            if len(node.args) != arity:
                msg = f"{node.func.id}() at position {position} takes {arity} argument"
                msg += f"{'s' if arity > 1 else ''}, not {len(node.args)}"
                raise ExpressionError(msg, position)
            stack.extend((arg, level, False) for arg in node.args)
        elif isinstance(node, ast.Name):
            _check_name(node.id, position, names, called=False)
        elif not (
            isinstance(node, ast.Constant)
            and type(node.value) in (int, float)
            and _NUMBER.fullmatch(source[node.col_offset : node.end_col_offset])
        ):
            what = source[node.col_offset : node.end_col_offset][:20]  # type: ignore[attr-defined]
            if isinstance(node, ast.Call):
                what += " (only functions are called: there is no implicit multiplication)"
            msg = f"{type(node).__name__} {what!r} at position {position} is not allowed; "
            raise ExpressionError(msg + _ALLOWED, position)
    return body, source, where


def _check_name(name: str, position: int, names: Mapping[str, Any], called: bool) -> None:
    if (name in FUNCTIONS) == called and (called or name in names):
        return
    if name in FUNCTIONS:
        msg = f"the function {name!r} at position {position} must be called, e.g. {name}(x)"
    elif name in names and called:
        msg = (
            f"{name!r} at position {position} is not a function; the functions are "
            f"{', '.join(FUNCTIONS)} (there is no implicit multiplication: write {name}*(...))"
        )
    else:
        close = difflib.get_close_matches(name, FUNCTIONS if called else [*names, *FUNCTIONS])
        hint = f" (did you mean {' or '.join(map(repr, close))}?)" if close else ""
        variables = [key for key, value in names.items() if value.is_Symbol]
        constants = [key for key, value in names.items() if not value.is_Symbol]
        msg = (
            f"unknown {'function' if called else 'name'} {name!r} at position {position}{hint};"
            f" allowed are the variables {', '.join(variables) or '(none)'}, the constants "
            f"{', '.join(constants)} and the functions {', '.join(FUNCTIONS)}"
        )
    raise ExpressionError(msg, position)


def _build(body: ast.expr, source: str, where: list[int], names: Mapping[str, Any]) -> Any:
    """The sympy expression of a checked syntax tree (recursion bounded by MAX_DEPTH)."""
    sp, seen = _sympy()[0], set()

    def build(node: Any) -> Any:
        if isinstance(node, ast.Constant):
            return _num(float(source[node.col_offset : node.end_col_offset]))
        if isinstance(node, ast.Name):
            return names[node.id]
        if isinstance(node, ast.UnaryOp):
            operand = build(node.operand)
            return operand if isinstance(node.op, ast.UAdd) else _normalize(-operand, seen)
        if isinstance(node, ast.Call):
            function, name = _FUNCTIONS[_ALIASES.get(node.func.id, node.func.id)]
            args = [build(arg) for arg in node.args]
            if any(arg is sp.nan for arg in args):  # as in float64 (and sympy errs on some)
                return sp.nan
            if all(arg.is_Number for arg in args):  # in float64, as evaluation would
                with np.errstate(all="ignore"):
                    return _num(float(function(*(float(arg) for arg in args))))
            return _normalize(getattr(sp, name)(*args), seen)
        if isinstance(node.op, ast.Pow):
            return power(build(node.left), build(node.right), node)
        chain, operands, terms = _CHAINS[type(node.op)], [], []
        while isinstance(node, ast.BinOp) and _CHAINS[type(node.op)] == chain:  # no recursion
            operands.append((node.op, node.right))
            node = node.left
        for op, operand in [(None, node), *reversed(operands)]:
            # -a*b as Mul(-1, a, b), as sympy prints it, not as (-a)*b with -a distributed
            while chain == "*" and not isinstance(op, ast.Div) and isinstance(operand, ast.UnaryOp):
                terms.append(sp.Integer(-1 if isinstance(operand.op, ast.USub) else 1))
                operand = operand.operand
            value = build(operand)
            if terms and terms[-1].is_Number and value.is_Number:  # as float64, left to right
                with np.errstate(all="ignore"):
                    terms[-1] = _num(float(_FOLD[type(op)](float(terms[-1]), float(value))))
                continue
            if isinstance(op, ast.Sub):
                value = -value
            elif isinstance(op, ast.Div):  # x/0 is oo*x (no zoo), as float64 divides
                value = (sp.oo if value == 0 else 1 / value) if value.is_Number else value**-1
            terms.append(value)
        return _normalize(sp.Add(*terms) if chain == "+" else sp.Mul(*terms), seen)

    def power(base: Any, exponent: Any, node: ast.BinOp) -> Any:
        position = where[source.index("**", node.left.end_col_offset or 0)]
        if exponent.is_Number:  # checked in float before sympy computes anything exactly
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
        return _normalize(base**exponent, seen)

    return build(body)


class Expression:
    """A parsed expression: immutable, hashable and picklable; ``tree`` is the sympy tree.

    Equal expressions have equal trees and the same declared ``variables``; ``text`` (the
    original text) does not count. ``str()`` is a text that :func:`parse` reads back to an
    equal expression.
    """

    __slots__ = ("_function", "free_variables", "text", "tree", "variables")

    def __init__(self, tree: Any, variables: Iterable[str], text: str = ""):
        free = frozenset(symbol.name for symbol in tree.free_symbols)  # the variables used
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

    is_constant = property(lambda self: not self.free_variables, doc="Whether no variable is used.")
    size = property(lambda self: _measure(self.tree)[0], doc="Nodes of the tree, repeats too.")
    height = property(lambda self: _measure(self.tree)[1], doc="Height of the tree.")

    def __call__(self, /, **values: Any) -> np.ndarray:
        """The value for arrays or scalars of the variables, broadcast, as a new float64 array.

        Every variable used needs a value; declared ones not used may be given and count for
        the shape (a constant expression gives an array of that shape, 0-d without values).
        Domain errors give nan or inf (the caller checks finiteness).
        """
        unknown = sorted(set(values) - set(self.variables))
        missing = sorted(self.free_variables - set(values))
        if unknown:
            msg = f"values given for {', '.join(unknown)}, which are not variables of "
            raise ExpressionError(f"{msg}{str(self)!r} (whose are {self.variables})")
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
        if self._function is None:  # numpy code printed from the tree (never from the text)
            sp, _, printer = _sympy()
            symbols = [_symbol(name) for name in self.variables]
            function = sp.lambdify(symbols, self.tree, "numpy", printer=printer, dummify=True)
            object.__setattr__(self, "_function", function)
        with np.errstate(all="ignore"):
            result = np.asarray(self._function(*(arrays.get(n, 0.0) for n in self.variables)))
        if np.iscomplexobj(result):  # not expected: the tree holds no complex number
            result = np.where(result.imag == 0, result.real, np.nan)
        return np.array(np.broadcast_to(result, shape), dtype=np.float64)

    def derivative(self, variable: str) -> Expression:
        """The symbolic derivative with respect to one of the declared variables."""
        if variable not in self.variables:
            msg = f"cannot differentiate with respect to {variable!r}: the variables are "
            raise ExpressionError(msg + (", ".join(self.variables) or "(none)"))
        symbol, tree, size, height = _symbol(variable), None, 0, 0
        if _measure(self.tree, symbol)[2] <= MAX_DERIVATIVE_NODES:
            try:
                tree = _normalize(self.tree.diff(symbol), set())
                size, height, _ = _measure(tree)
            except (RecursionError, TypeError, ValueError, ArithmeticError):  # sympy's limits
                tree = None
        if tree is None or size > MAX_DERIVATIVE_NODES or height > MAX_HEIGHT:
            text = str(self) if len(str(self)) <= 60 else str(self)[:57] + "..."
            msg = (
                f"the derivative of {text!r} with respect to {variable} is too large: a "
                f"derivative may have at most {MAX_DERIVATIVE_NODES} nodes (repeated subtrees "
                f"counted each time) and height {MAX_HEIGHT}"
            )
            raise ExpressionError(msg)
        return Expression(tree, self.variables)


@functools.cache
def _symbol(name: str) -> Any:
    return _sympy()[0].Symbol(name, real=True)


def _names(variables: Iterable[str], constants: Mapping[str, float] | None) -> dict[str, Any]:
    """The sympy value of each name: the variables' symbols, the constants' numbers, pi, e."""
    if isinstance(variables, str | bytes) or not isinstance(variables, Iterable):
        msg = f"variables must be a sequence of names such as ('x', 'y'), not {variables!r}"
        raise ExpressionError(msg)
    if not isinstance(constants, Mapping | None):
        msg = f"constants must be a mapping of names to numbers, not {type(constants).__name__}"
        raise ExpressionError(msg)
    names: dict[str, Any] = {}
    declared = [*((v, None) for v in variables), *(constants or {}).items()]
    for name, value in declared:
        role = "variable" if len(names) < len(declared) - len(constants or {}) else "constant"
        if not isinstance(name, str) or not _IDENTIFIER.fullmatch(name):
            msg = f"the {role} name {name!r} is not a name of the form [A-Za-z_][A-Za-z0-9_]*"
            raise ExpressionError(msg)
        if name in FUNCTIONS or name in _CONSTANTS or name.startswith("__"):
            raise ExpressionError(f"the {role} name {name!r} is reserved (a function, pi, e, __)")
        if name in names:
            what = "repeats a name" if role == "variable" else "has the name of a variable"
            raise ExpressionError(f"the {role} {name!r} {what}")
        if role == "variable":
            names[name] = _symbol(name)
            continue
        if isinstance(value, bool | np.bool_) or not isinstance(value, Real):
            msg = f"the constant {name!r} must be a real number, not {type(value).__name__}"
            raise ExpressionError(msg)
        try:
            number = float(value)
        except (OverflowError, TypeError, ValueError):  # a huge int, say
            number = math.inf
        if not math.isfinite(number):
            raise ExpressionError(f"the constant {name!r} must be finite, not {number}")
        names[name] = _num(number)
    return names | {name: _num(value) for name, value in _CONSTANTS.items()}


def parse(
    text: str | float, variables: Iterable[str] = (), constants: Mapping[str, float] | None = None
) -> Expression:
    """Parse ``text`` (or a bare number) into an :class:`Expression`, never executing code.

    ``variables`` stay variables (e.g. a grid's axes ``("theta1", "theta2")``); ``constants``
    give further names values, substituted at parse time. Raises ExpressionError for anything
    outside the grammar or the limits, and for invalid ``variables`` or ``constants``.
    """
    if isinstance(text, bool) or not isinstance(text, str | int | float):
        raise ExpressionError(f"an expression must be a string or a number, not {type(text)}")
    if not isinstance(text, str):
        try:
            value = float(text)
        except OverflowError:
            value = math.inf
        if not math.isfinite(value):
            raise ExpressionError(f"an expression given as a number must be finite, not {text}")
        text = str(text) if isinstance(text, int) and abs(text) < 2**53 else repr(value)
    if len(text) > MAX_LENGTH:
        msg = f"the expression has {len(text)} characters; at most {MAX_LENGTH} are allowed"
        raise ExpressionError(msg)
    names = _names(variables, constants)
    try:
        expression = _build(*_syntax_tree(str(text), names), names)
        if _measure(expression)[1] > MAX_HEIGHT:
            raise ExpressionError(_too_deep())
        return Expression(expression, tuple(v for v in names if names[v].is_Symbol), str(text))
    except RecursionError:
        failure = ExpressionError(_too_deep())
    except ExpressionError as err:
        failure = err
    # raised afresh, outside the handler: a shallow traceback and no context, which pickles
    # cheaply across processes (dask's workers pickle tracebacks too)
    raise ExpressionError(str(failure), failure.position)
