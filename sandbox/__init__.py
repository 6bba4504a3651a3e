"""Wrinkling sandbox: generalized Swift-Hohenberg theory on curved surfaces."""

__version__ = "0.1.0"
