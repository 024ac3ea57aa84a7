"""The root of every bad-input error of the package.

A scenario key, a parameter or a message field that cannot be used raises a subclass of
:class:`InputError`; its message names the key (or field) and the value, in one line, so that a
command-line tool can print it and exit 2 and a node can reject the input with that reason.
"""

from __future__ import annotations


class InputError(ValueError):
    """Bad input: the message says which key or field, which value and why."""
