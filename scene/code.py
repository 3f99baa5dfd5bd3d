"""What of a source file can change a result: its syntax tree, without docstrings and comments.

A stored result (a study record, a checkpoint) names the code it came from by
a hash of each Python file it loaded.  Hashing the bytes made every record
stale at a docstring's typo; :func:`source_hash` hashes the file's abstract
syntax tree instead (:func:`ast.parse`, which drops comments and layout)
with every docstring removed: the first statement of a module, class or
function when it is a string constant.  Everything else is code: a changed
constant, default, name, operator or statement changes the hash, and so does
a string that is not a docstring.  Hashes are of ``ast.dump`` of the tree
(field names included, line numbers not), so the same source gives the same
hash on any machine with the same Python minor version; a file that does not
parse is hashed by its bytes (it cannot run either).

``HASH_SCHEME`` names this rule in what is stored, so a reader can tell its
hashes from the byte hashes of older records (:mod:`studies.runner.solvers`).
"""
from __future__ import annotations

import ast
import hashlib
from pathlib import Path

HASH_SCHEME = "ast-without-docstrings"
_DOCUMENTED = (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)


def _without_docstrings(tree: ast.AST) -> ast.AST:
    for node in ast.walk(tree):
        if isinstance(node, _DOCUMENTED) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) \
                    and isinstance(first.value.value, str):
                node.body = node.body[1:] or [ast.Pass()]
    return tree


def code_text(source: str) -> str:
    """The part of ``source`` that can change what it computes, as text (``ast.dump``)."""
    return ast.dump(_without_docstrings(ast.parse(source)), annotate_fields=True, include_attributes=False)


def source_hash(path) -> str | None:
    """sha256[:16] of the file's code (:func:`code_text`); its bytes' if it does not parse;
    None if it cannot be read."""
    try:
        data = Path(path).read_bytes()
    except OSError:
        return None
    try:
        data = code_text(data.decode("utf-8")).encode()
    except (SyntaxError, UnicodeDecodeError, ValueError):
        pass
    return hashlib.sha256(data).hexdigest()[:16]


def byte_hash(path) -> str | None:
    """sha256[:16] of the file's bytes (the scheme of records written before :data:`HASH_SCHEME`)."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]
    except OSError:
        return None


def tree_hash(root) -> str:
    """One hash of the code of every ``*.py`` file below ``root`` (a package's folder)."""
    root = Path(root)
    lines = "".join(f"{p.relative_to(root).as_posix()}\0{source_hash(p)}\n" for p in sorted(root.rglob("*.py")))
    return hashlib.sha256(lines.encode()).hexdigest()[:16]
