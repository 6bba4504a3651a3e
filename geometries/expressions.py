"""Safe, whitelist-based parser for the small mathematical expressions of scene files.

Scene files hold expressions such as ``initial.expression: "0.1*cos(12*theta2)"`` or the
profile ``r: "a*sin(theta2)"`` of a surface of revolution, with ``constants: {a: 40}``.
sympy's ``sympify`` evaluates Python, so it would run whatever code a file someone sent
contains. This module never executes code: a hand-written tokenizer and recursive-descent
parser accept the grammar below and nothing else, and build a tree of small immutable nodes
that numpy evaluates and that can be differentiated symbolically.

Grammar (spaces, tabs and newlines between tokens are ignored)::

    expression := product (("+" | "-") product)*
    product    := unary (("*" | "/") unary)*
    unary      := ("+" | "-") unary | power
    power      := atom (("**" | "^") unary)?
    atom       := NUMBER | NAME | FUNCTION "(" expression ("," expression)* ")"
                | "(" expression ")"
    NUMBER     := a decimal literal: 1  1.5  .5  2.  1e-3  1.0E+3   (finite; no hex,
                  underscores or complex literals)
    NAME       := [A-Za-z_][A-Za-z0-9_]*: a declared variable, a declared constant, pi or e

As in Python, ``**`` binds tighter than a unary minus on its left and is right-associative:
``-x**2 == -(x**2)``, ``2**-1 == 0.5``, ``2**3**2 == 512``. ``^`` is an alias of ``**``
(sympy accepted it). The functions (:data:`FUNCTIONS`) take one argument, except
``atan2(y, x)`` (alias ``arctan2``): sin cos tan exp log (natural) sqrt abs sinh cosh tanh
arcsin (asin) arccos (acos) arctan (atan).

Limits, checked while parsing so that no input makes the parser hang or exhaust memory:
at most :data:`MAX_LENGTH` characters, :data:`MAX_DEPTH` levels of nesting (parentheses,
unary signs, function calls, exponents), :data:`MAX_NODES` nodes in the tree, and an
exponent without variables must have a value p with ``|p| <= MAX_EXPONENT``; a literal, or
a power of two numbers, that overflows to inf is an error too.

Constants (the declared ones, ``pi`` and ``e``) are substituted at parse time, and subtrees
without variables are folded into numbers where the result is finite (so a domain error
such as ``log(-1)`` stays in the tree and evaluates to nan). Evaluation uses numpy float64
under ``np.errstate(all="ignore")``: domain errors give nan or inf, never complex numbers
or exceptions, and the caller checks finiteness.

:meth:`Expression.derivative` differentiates symbolically (f**g with a variable exponent as
f**g*(g'*log(f) + g*f'/f), abs(f) as f/abs(f)*f') and simplifies lightly: numbers folded,
``*1``, ``+0`` and ``*0`` dropped, nested sums and products flattened, a factor that is
both multiplied and divided cancelled. Subtrees are shared rather than copied, and a
derivative larger than :data:`MAX_DERIVATIVE_NODES` is refused, so repeated derivatives
grow polynomially and never hang.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable, Hashable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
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
    "Call",
    "Expression",
    "ExpressionError",
    "Negative",
    "Node",
    "Number",
    "Power",
    "Product",
    "Sum",
    "Variable",
    "parse",
]

MAX_LENGTH = 4000
"""Most characters in the text of an expression."""
MAX_DEPTH = 64
"""Most levels of nesting: parentheses, unary signs, function calls and exponents."""
MAX_NODES = 2000
"""Most nodes in a parsed tree."""
MAX_EXPONENT = 1024.0
"""Largest magnitude of an exponent that contains no variable."""
MAX_HEIGHT = 4 * MAX_DEPTH + 4
"""Largest height of any tree. Between two levels of nesting the parser adds at most four
nodes to a path (a sum, a product, a power and a call or negation), so parsed trees never
exceed it; derivatives are checked against it, which keeps every recursion far from
Python's limit (parsing, differentiation) or avoids recursion altogether (the rest)."""
MAX_DERIVATIVE_NODES = 250_000
"""Largest tree (counted with shared subtrees repeated) that :meth:`Expression.derivative`
returns; the cost of evaluating and printing a tree is proportional to it. Derivatives grow
polynomially (the product rule repeats the other factors), so the second derivative of
an expression far inside the parsing limits can be refused; typical profiles stay at
tens of nodes."""
_DERIVATIVE_WORK = MAX_DERIVATIVE_NODES  # the budget of _Differentiation

# canonical name -> (numpy implementation, number of arguments)
_FUNCTIONS: dict[str, tuple[Callable[..., Any], int]] = {
    "sin": (np.sin, 1),
    "cos": (np.cos, 1),
    "tan": (np.tan, 1),
    "exp": (np.exp, 1),
    "log": (np.log, 1),
    "sqrt": (np.sqrt, 1),
    "abs": (np.abs, 1),
    "sinh": (np.sinh, 1),
    "cosh": (np.cosh, 1),
    "tanh": (np.tanh, 1),
    "arcsin": (np.arcsin, 1),
    "arccos": (np.arccos, 1),
    "arctan": (np.arctan, 1),
    "arctan2": (np.arctan2, 2),
}
_ALIASES = {"asin": "arcsin", "acos": "arccos", "atan": "arctan", "atan2": "arctan2"}

FUNCTIONS: tuple[str, ...] = (
    "sin",
    "cos",
    "tan",
    "exp",
    "log",
    "sqrt",
    "abs",
    "sinh",
    "cosh",
    "tanh",
    "arcsin",
    "asin",
    "arccos",
    "acos",
    "arctan",
    "atan",
    "atan2",
    "arctan2",
)
"""The names of the allowed functions, aliases included."""

_FUNCTION_NAMES = frozenset(FUNCTIONS)
_BUILTIN_CONSTANTS = {"pi": math.pi, "e": math.e}
_RESERVED = _FUNCTION_NAMES | frozenset(_BUILTIN_CONSTANTS)
_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_NUMBER = re.compile(r"(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_WORD_CHARACTERS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.")
_WHITESPACE = frozenset(" \t\r\n")
_SYMBOLS = "+-*/^(),"
_ALLOWED_TEXT = (
    "an expression may contain only numbers, names, the operators + - * / ** ^, "
    "parentheses, commas and whitespace"
)


class ExpressionError(ValueError):
    """An expression outside the grammar or the limits, or invalid arguments.

    ``position`` is the 0-based index of the offending character in the text, where there
    is one; the message names it too, together with what is allowed there.
    """

    def __init__(self, message: str, position: int | None = None):
        super().__init__(message)
        self.position = position


# --------------------------------------------------------------------------------------
# The tree


class Node:
    """A node of an expression tree: immutable, hashable, equal by structure.

    Every node caches ``size`` (nodes in its tree, shared subtrees counted each time),
    ``height`` and ``free`` (the variables it uses), derived from its children when it is
    made. Equality, hashing, printing, evaluation and pickling walk the tree with an
    explicit stack, so no tree within :data:`MAX_HEIGHT` can hit Python's recursion limit.
    """

    size: int
    height: int
    free: frozenset[str]
    _hash: int
    precedence = 5  # atoms; see _operand_text

    @property
    def children(self) -> tuple[Node, ...]:
        return ()

    def _label(self) -> Hashable:
        """What, besides its type and children, distinguishes the node."""
        return None

    @classmethod
    def _make(cls, label: Any, children: tuple[Node, ...]) -> Node:
        raise NotImplementedError

    def _evaluate(self, args: list[Any], values: Mapping[str, np.ndarray]) -> Any:
        raise NotImplementedError

    def _format(self, texts: list[str]) -> str:
        raise NotImplementedError

    def _setup(self, free: frozenset[str] = frozenset()) -> None:
        children = self.children
        for child in children:
            free |= child.free
        object.__setattr__(self, "size", 1 + sum(child.size for child in children))
        object.__setattr__(self, "height", 1 + max((c.height for c in children), default=0))
        object.__setattr__(self, "free", free)
        key = (type(self).__name__, self._label(), tuple(child._hash for child in children))
        object.__setattr__(self, "_hash", hash(key))

    def __hash__(self) -> int:
        return self._hash

    def __eq__(self, other: object) -> bool:
        if self is other:
            return True
        if not isinstance(other, Node):
            return NotImplemented
        if self._hash != other._hash or self.size != other.size:
            return False
        # a post-order sequence of (type, label, arity) determines a tree
        return all(
            type(a) is type(b) and len(a.children) == len(b.children) and a._label() == b._label()
            for a, b in zip(_postorder(self), _postorder(other), strict=True)
        )

    def __str__(self) -> str:
        return _bottom_up(self, lambda node, texts: node._format(texts))

    def __repr__(self) -> str:
        return f"{type(self).__name__}<{self}>"

    def __reduce__(self) -> tuple[Any, ...]:
        # flat, so that pickling a deep tree does not recurse
        items = tuple((type(n), n._label(), len(n.children)) for n in _postorder(self))
        return (_rebuild, (items,))


def _postorder(root: Node) -> Iterator[Node]:
    """The nodes of the tree under ``root``, children (left to right) before parents."""
    stack: list[tuple[Node, bool]] = [(root, False)]
    while stack:
        node, expanded = stack.pop()
        children = node.children
        if expanded or not children:
            yield node
        else:
            stack.append((node, True))
            stack.extend((child, False) for child in reversed(children))


def _bottom_up(root: Node, combine: Callable[[Node, list[Any]], Any]) -> Any:
    """Combine the results for the children of each node into the node's, without recursion."""
    results: list[Any] = []
    for node in _postorder(root):
        count = len(node.children)
        args = results[len(results) - count :] if count else []
        if count:
            del results[len(results) - count :]
        results.append(combine(node, args))
    return results[0]


def _rebuild(items: Sequence[tuple[type[Node], Hashable, int]]) -> Node:
    """Inverse of :meth:`Node.__reduce__`."""
    stack: list[Node] = []
    for cls, label, count in items:
        children = tuple(stack[len(stack) - count :]) if count else ()
        if count:
            del stack[len(stack) - count :]
        stack.append(cls._make(label, children))
    (root,) = stack
    return root


def _number_text(value: float) -> str:
    if value.is_integer() and abs(value) < 1e15:
        text = str(int(value))
        return "-0" if text == "0" and math.copysign(1.0, value) < 0 else text
    return repr(value)  # shortest text that reads back to the same float


def _operand_text(child: Node, text: str, lowest: int, later: bool = False) -> str:
    """``text`` of ``child``, parenthesised where the parent's precedence needs it.

    Precedences: 1 sum, 2 product, 3 negation (and negative numbers), 4 power, 5 atoms.
    Later operands that start with a minus get parentheses for readability (``x*(-2)``).
    """
    if child.precedence < lowest or (later and text.startswith("-")):
        return f"({text})"
    return text


@dataclass(frozen=True, eq=False, repr=False)
class Number(Node):
    """A finite float64 constant."""

    value: float

    def __post_init__(self) -> None:
        value = float(self.value)
        if not math.isfinite(value):
            raise ExpressionError(f"a number in an expression must be finite, not {value}")
        object.__setattr__(self, "value", value)
        self._setup()

    @property
    def precedence(self) -> int:
        return 3 if _number_text(self.value).startswith("-") else 5

    def _label(self) -> Hashable:
        return self.value

    @classmethod
    def _make(cls, label: Any, children: tuple[Node, ...]) -> Node:
        return cls(label)

    def _evaluate(self, args: list[Any], values: Mapping[str, np.ndarray]) -> Any:
        return np.float64(self.value)

    def _format(self, texts: list[str]) -> str:
        return _number_text(self.value)


@dataclass(frozen=True, eq=False, repr=False)
class Variable(Node):
    """A variable, given a value when the expression is evaluated."""

    name: str

    def __post_init__(self) -> None:
        self._setup(frozenset({self.name}))

    def _label(self) -> Hashable:
        return self.name

    @classmethod
    def _make(cls, label: Any, children: tuple[Node, ...]) -> Node:
        return cls(label)

    def _evaluate(self, args: list[Any], values: Mapping[str, np.ndarray]) -> Any:
        return values[self.name]

    def _format(self, texts: list[str]) -> str:
        return self.name


@dataclass(frozen=True, eq=False, repr=False)
class Negative(Node):
    """``-operand``."""

    operand: Node
    precedence = 3

    def __post_init__(self) -> None:
        self._setup()

    @property
    def children(self) -> tuple[Node, ...]:
        return (self.operand,)

    @classmethod
    def _make(cls, label: Any, children: tuple[Node, ...]) -> Node:
        return cls(*children)

    def _evaluate(self, args: list[Any], values: Mapping[str, np.ndarray]) -> Any:
        return np.negative(args[0])

    def _format(self, texts: list[str]) -> str:
        return "-" + _operand_text(self.operand, texts[0], 4)


@dataclass(frozen=True, eq=False, repr=False)
class Power(Node):
    """``base**exponent``."""

    base: Node
    exponent: Node
    precedence = 4

    def __post_init__(self) -> None:
        self._setup()

    @property
    def children(self) -> tuple[Node, ...]:
        return (self.base, self.exponent)

    @classmethod
    def _make(cls, label: Any, children: tuple[Node, ...]) -> Node:
        return cls(*children)

    def _evaluate(self, args: list[Any], values: Mapping[str, np.ndarray]) -> Any:
        return np.power(args[0], args[1])

    def _format(self, texts: list[str]) -> str:
        base = _operand_text(self.base, texts[0], 5)
        return base + "**" + _operand_text(self.exponent, texts[1], 4, later=True)


@dataclass(frozen=True, eq=False, repr=False)
class Call(Node):
    """``function(*args)``, with the canonical function name (aliases resolved)."""

    function: str
    args: tuple[Node, ...]

    def __post_init__(self) -> None:
        if self.function not in _FUNCTIONS or len(self.args) != _FUNCTIONS[self.function][1]:
            raise ExpressionError(f"no function {self.function} of {len(self.args)} arguments")
        object.__setattr__(self, "args", tuple(self.args))
        self._setup()

    @property
    def children(self) -> tuple[Node, ...]:
        return self.args

    def _label(self) -> Hashable:
        return self.function

    @classmethod
    def _make(cls, label: Any, children: tuple[Node, ...]) -> Node:
        return cls(label, children)

    def _evaluate(self, args: list[Any], values: Mapping[str, np.ndarray]) -> Any:
        return _FUNCTIONS[self.function][0](*args)

    def _format(self, texts: list[str]) -> str:
        return f"{self.function}({', '.join(texts)})"


_CHAIN_OPERATORS: dict[str, Callable[[Any, Any], Any]] = {
    "+": np.add,
    "-": np.subtract,
    "*": np.multiply,
    "/": np.divide,
}


@dataclass(frozen=True, eq=False, repr=False)
class _Chain(Node):
    """``operands[0] operators[0] operands[1] ...``, evaluated from the left as in Python.

    n-ary rather than nested binary nodes, so that a long sum is a shallow tree.
    """

    operands: tuple[Node, ...]
    operators: tuple[str, ...]
    _allowed = ""
    _separator = "{}"

    def __post_init__(self) -> None:
        object.__setattr__(self, "operands", tuple(self.operands))
        object.__setattr__(self, "operators", tuple(self.operators))
        if len(self.operands) < 2 or len(self.operators) != len(self.operands) - 1:
            raise ExpressionError(f"a {type(self).__name__} needs n >= 2 operands, n-1 operators")
        if any(op not in self._allowed for op in self.operators):
            raise ExpressionError(f"a {type(self).__name__} has only the operators {self._allowed}")
        self._setup()

    @property
    def children(self) -> tuple[Node, ...]:
        return self.operands

    def _label(self) -> Hashable:
        return self.operators

    @classmethod
    def _make(cls, label: Any, children: tuple[Node, ...]) -> Node:
        return cls(children, label)

    def _evaluate(self, args: list[Any], values: Mapping[str, np.ndarray]) -> Any:
        result = args[0]
        for operator, operand in zip(self.operators, args[1:], strict=True):
            result = _CHAIN_OPERATORS[operator](result, operand)
        return result

    def _format(self, texts: list[str]) -> str:
        lowest = self.precedence + 1
        parts = [_operand_text(self.operands[0], texts[0], lowest)]
        later = zip(self.operators, self.operands[1:], texts[1:], strict=True)
        for operator, operand, text in later:
            parts.append(self._separator.format(operator))
            parts.append(_operand_text(operand, text, lowest, later=True))
        return "".join(parts)


@dataclass(frozen=True, eq=False, repr=False)
class Sum(_Chain):
    """A chain of ``+`` and ``-``."""

    precedence = 1
    _allowed = "+-"
    _separator = " {} "


@dataclass(frozen=True, eq=False, repr=False)
class Product(_Chain):
    """A chain of ``*`` and ``/``."""

    precedence = 2
    _allowed = "*/"


def _distinct_postorder(root: Node) -> list[Node]:
    """Each distinct node object under ``root`` once, children before parents."""
    order: list[Node] = []
    seen: set[int] = set()
    stack: list[tuple[Node, bool]] = [(root, False)]
    while stack:
        node, expanded = stack.pop()
        if expanded:
            order.append(node)
        elif id(node) not in seen:
            seen.add(id(node))
            stack.append((node, True))
            stack.extend((child, False) for child in reversed(node.children))
    return order


def _evaluate(root: Node, values: Mapping[str, np.ndarray]) -> Any:
    """The value of the tree, each shared subtree (derivatives have many) computed once.

    A value is kept until its last parent has used it, so memory stays at the values alive
    at one time rather than one array per node.
    """
    order = _distinct_postorder(root)
    uses: dict[int, int] = {}
    for node in order:
        for child in node.children:
            uses[id(child)] = uses.get(id(child), 0) + 1
    results: dict[int, Any] = {}
    with np.errstate(all="ignore"):
        for node in order:
            args = [results[id(child)] for child in node.children]
            for child in node.children:
                uses[id(child)] -= 1
                if not uses[id(child)]:
                    del results[id(child)]
            results[id(node)] = node._evaluate(args, values)
    return results[id(root)]


def _fold(function: Callable[..., Any], *values: float) -> float | None:
    """``function`` of numbers in float64, as evaluation would compute it.

    None (do not fold) if the result is not finite, or is a zero that does not come from a
    zero (an underflow): the simplifications treat a number 0 as exact and drop what it
    multiplies, which must not turn 1e-200*1e-200/(1e-200*1e-200) into 0 rather than nan.
    A sum, though, is 0 only when exact.
    """
    with np.errstate(all="ignore"):
        result = float(function(*(np.float64(v) for v in values)))
    if not math.isfinite(result):
        return None
    if result == 0 and all(values) and function not in (np.add, np.subtract):
        return None
    return result


# --------------------------------------------------------------------------------------
# Tokenizer and parser


@dataclass(frozen=True)
class _Token:
    kind: str  # "number", "name", "symbol" or "end"
    text: str
    position: int
    value: float = 0.0

    def describe(self) -> str:
        if self.kind == "end":
            return "the end of the expression"
        return f"{self.kind} {self.text!r}"


def _tokenize(text: str) -> list[_Token]:
    tokens = []
    i, n = 0, len(text)
    while i < n:
        char = text[i]
        if char in _WHITESPACE:
            i += 1
        elif "0" <= char <= "9" or (char == "." and i + 1 < n and "0" <= text[i + 1] <= "9"):
            match = _NUMBER.match(text, i)
            assert match is not None  # a digit, or a dot and a digit, always match
            end = match.end()
            if end < n and text[end] in _WORD_CHARACTERS:  # 1j, 0x10, 1_0, 2e, 1.2.3, 2x
                while end < n and text[end] in _WORD_CHARACTERS:
                    end += 1
                msg = (
                    f"malformed number {text[i:end]!r} at position {i}: numbers are decimal "
                    "literals such as 1, 1.5, .5, 2., 1e-3 (no hex, underscores or complex "
                    "literals); write a product with '*', e.g. 2*x"
                )
                raise ExpressionError(msg, i)
            value = float(match.group())  # a validated decimal literal: no code, linear time
            if not math.isfinite(value):
                msg = f"the number {match.group()!r} at position {i} overflows to inf"
                raise ExpressionError(msg, i)
            tokens.append(_Token("number", match.group(), i, value))
            i = end
        elif char.isascii() and (char.isalpha() or char == "_"):
            match = _IDENTIFIER.match(text, i)
            assert match is not None
            tokens.append(_Token("name", match.group(), i))
            i = match.end()
        elif text.startswith("**", i):
            tokens.append(_Token("symbol", "**", i))
            i += 2
        elif char in _SYMBOLS:
            tokens.append(_Token("symbol", char, i))
            i += 1
        else:
            msg = f"unexpected character {char!r} at position {i}; {_ALLOWED_TEXT}"
            raise ExpressionError(msg, i)
    tokens.append(_Token("end", "", n))
    return tokens


class _Parser:
    """Recursive descent over the grammar of the module docstring, one method per rule.

    ``depth`` counts the levels of nesting entered; it is checked on entering each one, so
    the recursion (at most six frames a level: atom, call, expression, product, unary,
    power) stays far from Python's limit.
    """

    def __init__(self, text: str, variables: tuple[str, ...], constants: Mapping[str, float]):
        self.tokens = _tokenize(text)
        self.index = 0
        self.depth = 0
        self.variables = variables
        self.constants = constants

    def parse(self) -> Node:
        if self._peek().kind == "end":
            raise ExpressionError("the expression is empty", 0)
        node = self._expression()
        token = self._peek()
        if token.kind != "end":
            if token.text == ")":
                msg = f"unmatched ')' at position {token.position}"
            else:
                msg = (
                    f"unexpected {token.describe()} at position {token.position}; expected an "
                    "operator (+ - * / ** ^) or the end of the expression"
                )
                if token.kind in ("number", "name") or token.text == "(":
                    msg += " (there is no implicit multiplication: write 2*x)"
            raise ExpressionError(msg, token.position)
        return node

    # --- tokens and nesting

    def _peek(self) -> _Token:
        return self.tokens[self.index]

    def _next(self) -> _Token:
        token = self.tokens[self.index]
        self.index += 1
        return token

    def _at(self, *symbols: str) -> bool:
        token = self.tokens[self.index]
        return token.kind == "symbol" and token.text in symbols

    def _enter(self, token: _Token) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            msg = (
                f"the expression is nested too deeply at position {token.position} "
                f"({token.text!r}): at most {MAX_DEPTH} levels of parentheses, unary signs, "
                "function calls and exponents are allowed"
            )
            raise ExpressionError(msg, token.position)

    def _checked(self, node: Node, token: _Token) -> Node:
        if node.size > MAX_NODES:
            msg = (
                f"the expression is too large at position {token.position}: more than "
                f"{MAX_NODES} nodes"
            )
            raise ExpressionError(msg, token.position)
        return node

    def _close(self, opening: _Token) -> None:
        token = self._next()
        if not (token.kind == "symbol" and token.text == ")"):
            msg = (
                f"expected ')' to close the '(' at position {opening.position}, found "
                f"{token.describe()} at position {token.position}"
            )
            raise ExpressionError(msg, token.position)
        self.depth -= 1

    # --- grammar rules

    # (the rules are written out rather than shared through a helper: one frame fewer each)

    def _expression(self) -> Node:
        start = self._peek()
        operands = [self._product()]
        operators = []
        while self._at("+", "-"):
            operators.append(self._next().text)
            operands.append(self._product())
        return self._checked(_fold_chain(Sum, operands, operators), start)

    def _product(self) -> Node:
        start = self._peek()
        operands = [self._unary()]
        operators = []
        while self._at("*", "/"):
            operators.append(self._next().text)
            operands.append(self._unary())
        return self._checked(_fold_chain(Product, operands, operators), start)

    def _unary(self) -> Node:
        if self._at("+", "-"):
            sign = self._next()
            self._enter(sign)
            operand = self._unary()
            self.depth -= 1
            return operand if sign.text == "+" else self._checked(_neg(operand), sign)
        return self._power()

    def _power(self) -> Node:
        base = self._atom()
        if not self._at("**", "^"):
            return base
        operator = self._next()
        self._enter(operator)
        exponent = self._unary()  # right-associative, and 2**-1 is allowed
        self.depth -= 1
        return self._checked(_parse_power(base, exponent, operator), operator)

    def _atom(self) -> Node:
        token = self._next()
        if token.kind == "number":
            return Number(token.value)
        if token.kind == "name" and token.text in _FUNCTION_NAMES:
            return self._call(token)
        if token.kind == "name":
            return self._name(token)
        if token.kind == "symbol" and token.text == "(":
            self._enter(token)
            node = self._expression()
            self._close(token)
            return node
        if token.kind == "end":
            msg = (
                f"the expression ends at position {token.position} where a number, a name, "
                "a function call or '(' was expected"
            )
        else:
            msg = (
                f"unexpected {token.describe()} at position {token.position}; expected a "
                "number, a name, a function call or '('"
            )
        raise ExpressionError(msg, token.position)

    def _name(self, token: _Token) -> Node:
        """A variable or a constant."""
        name = token.text
        known = name in self.variables or name in self.constants or name in _BUILTIN_CONSTANTS
        if self._at("(") and known:
            msg = (
                f"{name!r} at position {token.position} is not a function; the functions "
                f"are {', '.join(FUNCTIONS)} (there is no implicit multiplication: write "
                f"{name}*(...))"
            )
            raise ExpressionError(msg, token.position)
        if name in self.variables:
            return Variable(name)
        if name in self.constants:
            return Number(self.constants[name])
        if name in _BUILTIN_CONSTANTS:
            return Number(_BUILTIN_CONSTANTS[name])
        if self._at("("):
            names: list[str] = list(FUNCTIONS)
            what = "function"
        else:
            names = [*self.variables, *self.constants, *_BUILTIN_CONSTANTS, *FUNCTIONS]
            what = "name"
        close = difflib.get_close_matches(name, names, n=3)
        hint = f" (did you mean {' or '.join(map(repr, close))}?)" if close else ""
        msg = (
            f"unknown {what} {name!r} at position {token.position}{hint}; allowed are the "
            f"variables {_listing(self.variables)}, the constants "
            f"{_listing([*self.constants, *_BUILTIN_CONSTANTS])} and the functions "
            f"{', '.join(FUNCTIONS)}"
        )
        raise ExpressionError(msg, token.position)

    def _call(self, token: _Token) -> Node:
        opening = self._next()
        if not (opening.kind == "symbol" and opening.text == "("):
            msg = (
                f"the function {token.text!r} at position {token.position} must be called "
                f"with its arguments in parentheses, e.g. {token.text}(x)"
            )
            raise ExpressionError(msg, token.position)
        self._enter(opening)
        args = []
        if not self._at(")"):
            args.append(self._expression())
            while self._at(","):
                self._next()
                args.append(self._expression())
        self._close(opening)
        function = _ALIASES.get(token.text, token.text)
        arity = _FUNCTIONS[function][1]
        if len(args) != arity:
            msg = (
                f"{token.text}() at position {token.position} takes {arity} "
                f"argument{'s' if arity > 1 else ''}, not {len(args)}"
            )
            raise ExpressionError(msg, token.position)
        return self._checked(_call(function, *args), token)


def _shortened(text: str, length: int = 60) -> str:
    return text if len(text) <= length else text[: length - 3] + "..."


def _listing(names: Sequence[str]) -> str:
    return ", ".join(names) if names else "(none)"


def _fold_chain(cls: type[_Chain], operands: list[Node], operators: list[str]) -> Node:
    """The chain, its leading numbers folded as left-to-right evaluation would combine them."""
    first, rest = operands[0], 1
    while rest < len(operands) and isinstance(first, Number) and isinstance(operands[rest], Number):
        value = _fold(_CHAIN_OPERATORS[operators[rest - 1]], first.value, operands[rest].value)
        if value is None:
            break
        first, rest = Number(value), rest + 1
    if rest == len(operands):
        return first
    return cls((first, *operands[rest:]), tuple(operators[rest - 1 :]))


def _parse_power(base: Node, exponent: Node, operator: _Token) -> Node:
    """``base**exponent``, with the bound on constant exponents (and folding)."""
    if not exponent.free:
        # Folded from the right already (the exponent was parsed first), in float64:
        # 9**9**9**9 stops at 9**387420489 without ever forming a big number.
        p = float(_evaluate(exponent, {}))
        if not (math.isfinite(p) and abs(p) <= MAX_EXPONENT):
            msg = (
                f"the exponent after {operator.text!r} at position {operator.position} is "
                f"{p:g}; an exponent without variables must be a finite number with "
                f"|p| <= {MAX_EXPONENT:g}"
            )
            raise ExpressionError(msg, operator.position)
        if isinstance(base, Number):
            with np.errstate(all="ignore"):
                value = float(np.power(np.float64(base.value), np.float64(p)))
            if math.isinf(value):
                msg = (
                    f"the power {_number_text(base.value)}{operator.text}{p:g} at position "
                    f"{operator.position} overflows to inf"
                )
                raise ExpressionError(msg, operator.position)
            folded = _fold(np.power, base.value, p)  # not a nan, nor an underflow
            if folded is not None:
                return Number(folded)
    return Power(base, exponent)


# --------------------------------------------------------------------------------------
# Building nodes with light simplification (used by the parser for folding, and by the
# derivative, whose raw product and chain rules would otherwise fill the tree with *1, +0
# and *0 terms)

_ZERO, _ONE, _TWO, _HALF = Number(0.0), Number(1.0), Number(2.0), Number(0.5)


def _neg(node: Node) -> Node:
    """``-node``, folded into numbers, double negations and leading coefficients."""
    if isinstance(node, Number):
        return Number(-node.value)
    if isinstance(node, Negative):
        return node.operand
    if isinstance(node, Product) and isinstance(node.operands[0], Number):
        return Product((Number(-node.operands[0].value), *node.operands[1:]), node.operators)
    return Negative(node)


def _call(function: str, *args: Node) -> Node:
    """``function(*args)``, folded when the arguments are numbers and the result is finite."""
    numbers = [arg.value for arg in args if isinstance(arg, Number)]
    if len(numbers) == len(args):
        value = _fold(_FUNCTIONS[function][0], *numbers)
        if value is not None:
            return Number(value)
    return Call(function, args)


def _pow(base: Node, exponent: Node) -> Node:
    if isinstance(exponent, Number):
        if exponent.value == 0:
            return _ONE
        if exponent.value == 1:
            return base
        if isinstance(base, Number):
            value = _fold(np.power, base.value, exponent.value)
            if value is not None:
                return Number(value)
        if (
            isinstance(base, Power)
            and isinstance(base.exponent, Number)
            and base.exponent.value.is_integer()
            and exponent.value.is_integer()
        ):  # (f**p)**q == f**(p*q) for integers (the quotient rule squares powers)
            return _pow(base.base, Number(base.exponent.value * exponent.value))
    return Power(base, exponent)


def _add(terms: Iterable[tuple[int, Node]]) -> Node:
    """The sum of ``sign * term``: nested sums flattened, numbers collected into one leading
    constant, zeros dropped."""
    constant = 0.0
    kept: list[tuple[int, Node]] = []
    pending = list(terms)[::-1]
    while pending:
        sign, node = pending.pop()
        if isinstance(node, Sum):
            signs = (1, *(1 if op == "+" else -1 for op in node.operators))
            pending.extend(
                (sign * s, n) for s, n in reversed(list(zip(signs, node.operands, strict=True)))
            )
        elif isinstance(node, Negative):
            pending.append((-sign, node.operand))
        elif isinstance(node, Product) and isinstance(node.operands[0], Number):
            if node.operands[0].value < 0:  # x + -2*y -> x - 2*y
                pending.append((-sign, _neg(node)))
            else:
                kept.append((sign, node))
        elif isinstance(node, Number):
            value = _fold(np.add, constant, sign * node.value)
            if value is None:
                kept.append((sign, node))
            else:
                constant = value
        else:
            kept.append((sign, node))
    if constant != 0:
        kept.insert(0, (1, Number(constant)))
    if not kept:
        return _ZERO
    first = kept[0][1] if kept[0][0] > 0 else _neg(kept[0][1])
    if len(kept) == 1:
        return first
    operators = tuple("+" if sign > 0 else "-" for sign, _ in kept[1:])
    return Sum((first, *(node for _, node in kept[1:])), operators)


def _mul(factors: Iterable[tuple[str, Node]]) -> Node:
    """The product of ``("*" | "/", factor)``: nested products flattened, numbers and signs
    collected into one leading coefficient, factors of 1 dropped, and 0 if a factor is 0."""
    coefficient = 1.0
    kept: list[tuple[str, Node]] = []
    pending = list(factors)[::-1]
    while pending:
        op, node = pending.pop()
        if isinstance(node, Product):
            inner = [("*", node.operands[0]), *zip(node.operators, node.operands[1:], strict=True)]
            if op == "/":
                inner = [("/" if o == "*" else "*", n) for o, n in inner]
            pending.extend(reversed(inner))
        elif isinstance(node, Negative):
            coefficient = -coefficient
            pending.append((op, node.operand))
        elif isinstance(node, Number) and (op == "*" or node.value != 0):
            value = _fold(_CHAIN_OPERATORS[op], coefficient, node.value)
            if value is None:
                kept.append((op, node))
            else:
                coefficient = value
        else:
            kept.append((op, node))
    if coefficient == 0:
        return _ZERO
    # multiplications first (x/y*z -> x*z/y), and a factor both multiplied and divided
    # cancels (x*y/x -> y: this drops the nan of 0/0, which is what the derivative wants)
    numerator = [node for op, node in kept if op == "*"]
    denominator = []
    for node in (node for op, node in kept if op == "/"):
        if node in numerator:
            numerator.remove(node)
        else:
            denominator.append(node)
    kept = [("*", node) for node in numerator] + [("/", node) for node in denominator]
    magnitude = abs(coefficient)
    if magnitude != 1 or not kept or kept[0][0] == "/":
        kept.insert(0, ("*", Number(magnitude)))
    if len(kept) == 1:
        node = kept[0][1]
    else:
        node = Product(tuple(n for _, n in kept), tuple(op for op, _ in kept[1:]))
    return _neg(node) if coefficient < 0 else node


def _is_zero(node: Node) -> bool:
    return isinstance(node, Number) and node.value == 0


class _Differentiation:
    """d/d``variable`` of trees, one Python frame per level of the tree (at most MAX_HEIGHT).

    ``memo`` (by identity) differentiates a subtree shared by several parents once, so the
    work is proportional to the number of distinct nodes; ``work`` adds up the operands of
    the nodes made, and stops the differentiation as soon as it exceeds the budget (or a
    single node exceeds MAX_DERIVATIVE_NODES), so that a derivative too large to use is
    refused quickly rather than built.
    """

    def __init__(self, variable: str, budget: int):
        self.variable = variable
        self.memo: dict[int, Node] = {}
        self.work = 0
        self.budget = budget

    def _charge(self, node: Node) -> Node:
        self.work += 1 + len(node.children)  # what making it cost
        if self.work > self.budget or node.size > MAX_DERIVATIVE_NODES:
            raise _DerivativeTooLargeError
        return node

    def of(self, node: Node) -> Node:
        if self.variable not in node.free:
            return _ZERO
        if id(node) in self.memo:
            return self.memo[id(node)]
        result: Node
        match node:
            case Variable():
                result = _ONE
            case Negative(operand=f):
                result = _neg(self.of(f))
            case Sum(operands=terms, operators=ops):
                signs = (1, *(1 if op == "+" else -1 for op in ops))
                parts = []
                for sign, term in zip(signs, terms, strict=True):
                    parts.append((sign, self.of(term)))
                result = _add(parts)
            case Product(operands=operands, operators=ops):
                factors = [("*", operands[0]), *zip(ops, operands[1:], strict=True)]
                parts = []
                for i, (op, f) in enumerate(factors):
                    df = self.of(f)
                    if _is_zero(df):
                        continue
                    others = factors[:i] + factors[i + 1 :]
                    if op == "*":  # product rule: replace f by f'
                        term = _mul([*others, ("*", df)])
                        parts.append((1, self._charge(term)))
                    else:  # quotient rule: replace /f by * -f'/f**2
                        term = _mul([*others, ("*", df), ("/", _pow(f, _TWO))])
                        parts.append((-1, self._charge(term)))
                result = _add(parts)
            case Power(base=f, exponent=g):
                df = self.of(f)
                if self.variable not in g.free:  # p * f**(p-1) * f'
                    exponent = _add([(1, g), (-1, _ONE)])
                    result = _mul([("*", g), ("*", _pow(f, exponent)), ("*", df)])
                else:  # f**g * (g' log f + g f'/f)
                    dg = self.of(g)
                    log_part = _mul([("*", dg), ("*", _call("log", f))])
                    base_part = _mul([("*", g), ("*", df), ("/", f)])
                    result = _mul([("*", node), ("*", _add([(1, log_part), (1, base_part)]))])
            case Call(function="arctan2", args=(y, x)):  # (x y' - y x') / (x**2 + y**2)
                dy, dx = self.of(y), self.of(x)
                numerator = _add(
                    [(1, _mul([("*", x), ("*", dy)])), (-1, _mul([("*", y), ("*", dx)]))]
                )
                denominator = _add([(1, _pow(x, _TWO)), (1, _pow(y, _TWO))])
                result = _mul([("*", numerator), ("/", denominator)])
            case Call(args=(g,)):
                result = _mul([*_outer_derivative(node, g), ("*", self.of(g))])
            case _:  # pragma: no cover - every node type is handled above
                raise TypeError(f"cannot differentiate {node!r}")
        self.memo[id(node)] = self._charge(result)
        return result


class _DerivativeTooLargeError(Exception):
    """Raised inside :class:`_Differentiation` when the work exceeds its budget."""


def _outer_derivative(node: Call, g: Node) -> list[tuple[str, Node]]:
    """The factors of f'(g) for ``node = f(g)`` (the chain rule supplies the g')."""
    match node.function:
        case "sin":
            return [("*", _call("cos", g))]
        case "cos":
            return [("*", _neg(_call("sin", g)))]
        case "tan":
            return [("/", _pow(_call("cos", g), _TWO))]
        case "exp":
            return [("*", node)]
        case "log":
            return [("/", g)]
        case "sqrt":
            return [("*", _HALF), ("/", node)]
        case "abs":  # sign(g), nan at g == 0
            return [("*", g), ("/", node)]
        case "sinh":
            return [("*", _call("cosh", g))]
        case "cosh":
            return [("*", _call("sinh", g))]
        case "tanh":
            return [("*", _add([(1, _ONE), (-1, _pow(node, _TWO))]))]
        case "arcsin":
            return [("/", _call("sqrt", _add([(1, _ONE), (-1, _pow(g, _TWO))])))]
        case "arccos":
            return [
                ("*", Number(-1.0)),
                ("/", _call("sqrt", _add([(1, _ONE), (-1, _pow(g, _TWO))]))),
            ]
        case "arctan":
            return [("/", _add([(1, _ONE), (1, _pow(g, _TWO))]))]
    raise TypeError(f"cannot differentiate {node!r}")  # pragma: no cover


# --------------------------------------------------------------------------------------
# Public API


@dataclass(frozen=True, repr=False)
class Expression:
    """A parsed expression: immutable, hashable and picklable.

    Equal expressions have equal trees and the same declared ``variables``; ``text`` (the
    original text) does not take part. ``str()`` gives a canonical text that :func:`parse`
    reads back to an equal tree.
    """

    tree: Node
    variables: tuple[str, ...]
    text: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "variables", tuple(self.variables))

    def __str__(self) -> str:
        return str(self.tree)

    def __repr__(self) -> str:
        return f"Expression({str(self)!r}, variables={self.variables!r})"

    @property
    def free_variables(self) -> frozenset[str]:
        """The variables the expression actually uses."""
        return self.tree.free

    @property
    def is_constant(self) -> bool:
        """Whether the expression uses no variable."""
        return not self.tree.free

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
        missing = sorted(self.tree.free - set(values))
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
        result = _evaluate(self.tree, arrays)
        return np.array(np.broadcast_to(result, shape), dtype=np.float64)

    def derivative(self, variable: str) -> Expression:
        """The symbolic derivative with respect to one of the declared variables."""
        if variable not in self.variables:
            msg = (
                f"cannot differentiate with respect to {variable!r}: the variables are "
                f"{_listing(self.variables)}"
            )
            raise ExpressionError(msg)
        try:
            tree = _Differentiation(variable, _DERIVATIVE_WORK).of(self.tree)
        except _DerivativeTooLargeError:
            tree = None
        if tree is None or tree.height > MAX_HEIGHT or tree.size > MAX_DERIVATIVE_NODES:
            msg = (
                f"the derivative of {_shortened(str(self))!r} with respect to {variable} is "
                f"too large: a derivative may have at most {MAX_DERIVATIVE_NODES} nodes "
                f"(shared subtrees counted each time) and height {MAX_HEIGHT}"
            )
            raise ExpressionError(msg)
        return Expression(tree, self.variables, str(tree))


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
    if name in _RESERVED:
        msg = f"the {role} name {name!r} is reserved (a function, pi or e)"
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
    names = _check_variables(variables)
    values = _check_constants(constants, names)
    try:
        tree = _Parser(source, names, values).parse()
    except ExpressionError as err:
        failure = err
    else:
        return Expression(tree, names, source)
    # raised afresh, outside the handler: the error then carries a shallow traceback and
    # no context, not a chain through every level of the descent, so that it pickles
    # cheaply across processes (dask's workers pickle tracebacks too)
    raise ExpressionError(str(failure), failure.position)
