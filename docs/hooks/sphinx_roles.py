"""MkDocs hook: render the Sphinx roles of the package's docstrings as plain code.

The docstrings use reST roles (:class:`X`, :func:`~a.b.f`, ...), which Markdown
renders as the role name followed by code. This hook drops the role name, and for
``~a.b.f`` keeps ``f`` only, as Sphinx would display it.
"""

from __future__ import annotations

import re

_ROLE = re.compile(
    r":(?:py:)?(?:class|func|meth|mod|data|attr|obj|exc|const):<code>(~?)([^<]*)</code>"
)


def _plain(match: re.Match[str]) -> str:
    tilde, name = match.groups()
    return f"<code>{name.rsplit('.', 1)[-1] if tilde else name}</code>"


def on_page_content(html: str, **kwargs) -> str:
    return _ROLE.sub(_plain, html)
