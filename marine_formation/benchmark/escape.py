"""Text from a run (controller specs, scenario names, the command line, ``--title``, a downloaded results.json)
made safe for where it is shown: Markdown that the docs site renders as HTML, and HTML itself
(``html.escape``). Nothing a user typed reaches a page as markup."""

from __future__ import annotations


# Markdown's own markup that could make a link, an attribute or an HTML element of plain text: brackets
# ([x](javascript:...)), braces (attr_list's {: onclick=...}, which the site enables), angle brackets (raw HTML,
# autolinks), the ampersand (entities) and the table's column bar
_MARKDOWN = str.maketrans({"&": "&amp;", "<": "&lt;", ">": "&gt;", "[": "&#91;", "]": "&#93;", "|": "&#124;",
                           "{": "&#123;", "}": "&#125;",
                           "\\": "&#92;", "`": "&#96;", "\n": " ", "\r": " "})


def md_text(value) -> str:
    """``value`` as Markdown text that renders as exactly these characters (on one line)."""
    return str(value).translate(_MARKDOWN)


def md_code(value) -> str:
    """``value`` as inline code: a code span where it holds no backtick or line break (its content is shown
    literally), else an HTML ``<code>`` element of the escaped text."""
    text = str(value)
    if not any(c in text for c in "`\n\r|{}"):
        return f"`{text}`"
    return f"<code>{md_text(text)}</code>"


__all__ = ["md_text", "md_code"]
