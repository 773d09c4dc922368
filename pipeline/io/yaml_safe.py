"""YAML for untrusted files (take manifests, parameter files): PyYAML's safe loader with a bound on aliases.

``yaml.safe_load`` builds a shared node for each alias, so a "billion laughs" document (nine levels of ten
aliases each) loads in microseconds, but whatever walks the result (validation, JSON for provenance) meets
10⁹ leaves and runs out of memory. Here the composed node graph is measured before anything is built: a
document whose aliases expand to more than :data:`MAX_NODES` nodes, or that refers to itself, is refused.
"""

from __future__ import annotations

import os

import yaml
from yaml.nodes import MappingNode, Node, SequenceNode

from pipeline.errors import InputError
from pipeline.io.inputs import read_text

#: nodes a document may expand to; a take manifest or params.yaml has a few hundred
MAX_NODES = 100_000


def _expanded_size(root: Node, source: str) -> int:
    """Nodes in ``root`` with every alias expanded (each shared node counted once per reference)."""
    size: dict[int, int] = {}
    on_path: set[int] = set()
    # Iterative post-order walk: documents may nest deeper than Python's recursion limit allows.
    stack: list[tuple[Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        children: list[Node] = []
        if isinstance(node, SequenceNode):
            children = list(node.value)
        elif isinstance(node, MappingNode):
            children = [n for pair in node.value for n in pair]
        if done:
            on_path.discard(key)
            size[key] = min(1 + sum(size[id(c)] for c in children), MAX_NODES + 1)
            continue
        if key in size:
            continue
        if key in on_path:
            line = node.start_mark.line + 1 if node.start_mark else "?"
            raise InputError(f"{source}: line {line}: a YAML alias refers to the node that contains it")
        on_path.add(key)
        stack.append((node, True))
        for child in children:
            if id(child) in on_path:
                line = child.start_mark.line + 1 if child.start_mark else "?"
                raise InputError(f"{source}: line {line}: a YAML alias refers to the node that contains it")
            if id(child) not in size:
                stack.append((child, False))
    return size[id(root)]


def loads(text: str, source: str) -> object:
    """The YAML document ``text`` (from ``source``, named in errors) as Python objects, aliases bounded."""
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        if _expanded_size(node, source) > MAX_NODES:
            raise InputError(
                f"{source}: YAML aliases expand to more than {MAX_NODES} values "
                "(refused: a document of nested aliases can exhaust memory)"
            )
        return loader.construct_document(node)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise InputError(f"{source}: not valid YAML: {where}{problem}") from exc
    finally:
        loader.dispose()


def load(path: str | os.PathLike, what: str = "YAML file") -> object:
    """The YAML file ``path`` (read as UTF-8, its bytes hashed for provenance), aliases bounded."""
    return loads(read_text(path, what), str(path))
