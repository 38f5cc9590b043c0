"""The one redaction of storage URLs: every URL crawlergrip prints goes through :func:`redact_url`.

A storage URL can carry secrets in two places: the password of its userinfo
(``postgresql://user:PASSWORD@host/db``) and query parameters
(``...?password=...``, ``?sslpassword=...``, ``?token=...``). Both are
replaced by ``***`` with the URL parsed by :mod:`urllib.parse`, so a
password that contains ``@``, ``:`` or ``/`` is hidden whole. The CLI, the
study summary and record, error messages about a storage and the report all
use it; :func:`redact_text` removes the same secrets from any other text (an
error message of a database driver that quotes the URL or the password).
"""

from __future__ import annotations

import re
from urllib.parse import parse_qsl, quote, quote_plus, unquote, urlencode, urlsplit

__all__ = ["redact_url", "redact_text", "unencoded_userinfo", "SECRET_QUERY_KEYS", "MASK"]

#: What a secret is replaced by.
MASK = "***"

#: Query parameters whose values are secrets (compared case-insensitively, ``-`` read as ``_``).
SECRET_QUERY_KEYS: frozenset[str] = frozenset(
    {
        "password",
        "passwd",
        "pwd",
        "pass",
        "sslpassword",
        "secret",
        "client_secret",
        "token",
        "access_token",
        "auth_token",
        "refresh_token",
        "api_key",
        "apikey",
        "key",
        "auth",
        "credentials",
        "sig",
        "signature",
    }
)


def _is_secret(key: str) -> bool:
    k = key.strip().lower().replace("-", "_")
    return k in SECRET_QUERY_KEYS or k.endswith(("password", "_token", "_secret"))


def _split(url: str):
    """``urlsplit`` of ``url`` and whether it has an authority (``//``) part.

    A text with userinfo but no ``scheme://`` is read as a bare authority.
    A userinfo with an unencoded ``/`` (which ends the authority for the URL
    grammar, so that part of a password would land in the path) is parsed
    with the ``/`` of everything before the last ``@`` encoded.
    """
    bare = "://" not in url and "@" in url
    text = "//" + url if bare else url
    parts = urlsplit(text)
    if parts.netloc and "@" in parts.path:
        head, _, _ = text.partition("?")
        cut = head.rfind("@")
        start = text.index("//") + 2
        text = text[:start] + text[start:cut].replace("/", "%2F") + text[cut:]
        parts = urlsplit(text)
    has_authority = bare or text.partition(":")[2].startswith("//")
    return parts, has_authority, bare


def redact_url(url: str | None, *, hide_user: bool = False) -> str:
    """``url`` with its secrets replaced by ``***``.

    Parameters
    ----------
    url : str or None
        A storage URL or storage text (``sqlite:///x.db``, ``journal:PATH``,
        ``postgresql://user:pw@host:5432/db?sslmode=require``, ...). None
        gives ``""``.
    hide_user : bool
        Also hide the user name (the whole userinfo becomes ``***``), as the
        report does.

    Returns
    -------
    str
        The URL with the userinfo password and the values of secret query
        parameters (see :data:`SECRET_QUERY_KEYS`) replaced by ``***``;
        anything else unchanged (a URL without secrets is returned as
        given). A text that cannot be parsed as a URL is returned as ``***``
        when it holds an ``@`` (it may hold a password), else unchanged.
    """
    if url is None:
        return ""
    text = str(url)
    try:
        parts, has_authority, bare = _split(text)
        changed = False
        netloc = parts.netloc
        if "@" in netloc:
            userinfo, _, hostport = netloc.rpartition("@")
            user, has_pw, _ = userinfo.partition(":")
            if hide_user:
                netloc, changed = f"{MASK}@{hostport}", True
            elif has_pw:
                netloc, changed = f"{user}:{MASK}@{hostport}", True
        query = parts.query
        if query:
            pairs = parse_qsl(query, keep_blank_values=True)
            if any(_is_secret(k) for k, _ in pairs):
                changed = True
                query = urlencode(
                    [(k, MASK if _is_secret(k) else v) for k, v in pairs], safe="*/:,", quote_via=quote
                )
        if not changed:
            return text
        out = "" if bare else f"{parts.scheme}:"
        if has_authority:
            out += "" if bare else "//"
            out += netloc
        out += parts.path
        if query:
            out += f"?{query}"
        if parts.fragment:
            out += f"#{parts.fragment}"
        return out
    except ValueError:  # e.g. an invalid port or IPv6 literal: say nothing that could be a secret
        return MASK if "@" in text else text


def unencoded_userinfo(url: str) -> bool:
    """Whether the user or password of ``url`` holds a raw ``@`` or ``/`` (they must be written %40, %2F).

    Database drivers split such a URL at the first ``@`` and would take the
    rest of the password for the host name (and print it in their errors).
    """
    text = str(url)
    if "://" not in text:
        return False
    try:
        parts = urlsplit(text)
    except ValueError:
        return False
    return parts.netloc.count("@") > 1 or (bool(parts.netloc) and "@" in parts.path.partition("?")[0])


def _secrets(url: str) -> list[str]:
    """The secret substrings of ``url`` (raw and percent-decoded), longest first."""
    out: set[str] = set()
    try:
        parts, _, _ = _split(str(url))
    except ValueError:
        return []
    userinfo, at, _ = parts.netloc.rpartition("@")
    if at and ":" in userinfo:
        pw = userinfo.partition(":")[2]
        out.update({pw, unquote(pw)})
        # pieces a driver may print on their own after splitting the password at a raw '@' or ':'
        out.update(piece for piece in re.split(r"[@:/]", pw) if len(piece) >= 3)
    for k, v in parse_qsl(parts.query, keep_blank_values=True):
        if _is_secret(k) and v:
            out.update({v, quote(v, safe=""), quote_plus(v)})
    return sorted((s for s in out if s), key=len, reverse=True)


def redact_text(text: str, url: str | None) -> str:
    """``text`` with ``url`` and each of its secrets replaced (for messages that quote a storage URL).

    Parameters
    ----------
    text : str
        Any message, e.g. a database driver's error.
    url : str or None
        The storage URL whose secrets must not appear.

    Returns
    -------
    str
        ``text`` with every occurrence of ``url`` replaced by
        :func:`redact_url` of it, and every remaining occurrence of one of
        its secrets by ``***``.
    """
    if not url:
        return text
    out = text.replace(str(url), redact_url(url))
    for s in _secrets(str(url)):
        out = re.sub(re.escape(s), MASK, out)
    return out
