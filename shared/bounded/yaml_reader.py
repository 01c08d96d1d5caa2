"""`load_yaml`: one YAML document from an untrusted file, bounded like `load_json`.

PyYAML's safe loader (no Python objects) with the checks it lacks, made on the event stream
before any node or value is built (with libyaml, its C parser gives the events and composes the
document only once they passed; without it, the pure-Python loader checks while composing):

- size first (``max_bytes``);
- aliases: at most ``max_aliases`` (0 by default: anchors may be declared but ``*ref`` is
  refused), and every alias counts the whole node it expands to, so a "billion laughs" document
  exceeds ``max_nodes`` after a few aliases instead of expanding;
- nesting depth <= ``max_depth``, scalars <= ``max_string_chars``, nodes <= ``max_nodes``;
- a key given twice in one mapping is refused (PyYAML silently keeps the last one), and so is a
  key that is not a string (``string_keys``: our documents, like JSON, only have string keys);
- integers of at most ``max_number_chars`` characters; floats finite (``.inf`` / ``.nan`` refused).

Errors name the input and the line: `BoundedInputError` only. Pure; thread safe.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import yaml

from shared.bounded._common import bounded_text, contained
from shared.bounded.errors import BoundedInputError

_MERGE_TAG = "tag:yaml.org,2002:merge"


@dataclass(frozen=True)
class YamlLimits:
    max_bytes: int = 1 << 20
    max_depth: int = 32
    max_nodes: int = 100_000
    max_aliases: int = 0
    max_string_chars: int = 65_536
    max_number_chars: int = 40
    string_keys: bool = True


class _Bounded:
    """The checks made while values are built (both loaders): duplicate keys, numbers."""

    limits: YamlLimits
    what: str

    def _where(self, mark: Any) -> str:
        return f"{self.what}: line {mark.line + 1}" if mark is not None else self.what

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        if isinstance(node, yaml.MappingNode):
            seen: set[Any] = set()
            for key_node, _ in node.value:
                if key_node.tag == _MERGE_TAG:
                    continue
                key = self.construct_object(key_node, deep=True)
                if self.limits.string_keys and not isinstance(key, str):
                    raise BoundedInputError(f"{self._where(key_node.start_mark)}: key {key!r:.80} is not a string")
                try:
                    dup = key in seen
                except TypeError:
                    continue      # unhashable keys are refused by PyYAML itself
                if dup:
                    raise BoundedInputError(f"{self._where(key_node.start_mark)}: key {key!r:.80} is given "
                                            "twice in one mapping")
                seen.add(key)
        return super().construct_mapping(node, deep=deep)

    def _number_text(self, node: Any) -> str:
        text = str(node.value)
        if len(text) > self.limits.max_number_chars:
            raise BoundedInputError(f"{self._where(node.start_mark)}: number {text[:16]}... has {len(text)} "
                                    f"characters, more than {self.limits.max_number_chars}")
        return text

    def construct_bounded_int(self, node: Any) -> int:
        self._number_text(node)
        value: int = self.construct_yaml_int(node)
        return value

    def construct_bounded_float(self, node: Any) -> float:
        self._number_text(node)
        value: float = self.construct_yaml_float(node)
        if not math.isfinite(value):
            raise BoundedInputError(f"{self._where(node.start_mark)}: {node.value} is not a finite number")
        return value



class _Loader(_Bounded, yaml.SafeLoader):
    """A SafeLoader that counts while composing (one instance per document; without libyaml)."""

    def __init__(self, stream: str, limits: YamlLimits, what: str) -> None:
        yaml.SafeLoader.__init__(self, stream)
        self.limits, self.what = limits, what
        self._depth = 0
        self._nodes = 0
        self._aliases = 0
        self._anchor_nodes: dict[str, int] = {}

    def compose_node(self, parent: Any, index: Any) -> Any:
        event = self.peek_event()
        lim = self.limits
        if isinstance(event, yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > lim.max_aliases:
                raise BoundedInputError(f"{self._where(event.start_mark)}: YAML alias *{event.anchor} refused "
                                        f"(at most {lim.max_aliases} aliases)")
            self._count(self._anchor_nodes.get(event.anchor, 1), event.start_mark)
            return super().compose_node(parent, index)
        self._depth += 1
        if self._depth > lim.max_depth:
            raise BoundedInputError(f"{self._where(event.start_mark)}: nested deeper than {lim.max_depth} levels")
        before = self._nodes
        try:
            self._count(1, event.start_mark)
            if isinstance(event, yaml.ScalarEvent) and len(event.value) > lim.max_string_chars:
                raise BoundedInputError(f"{self._where(event.start_mark)}: a value of {len(event.value)} "
                                        f"characters, more than {lim.max_string_chars}")
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
        anchor = getattr(event, "anchor", None)
        if anchor:
            self._anchor_nodes[anchor] = self._nodes - before
        return node

    def _count(self, n: int, mark: Any) -> None:
        self._nodes += n
        if self._nodes > self.limits.max_nodes:
            raise BoundedInputError(f"{self._where(mark)}: more than {self.limits.max_nodes} values "
                                    "(aliases count what they expand to)")


_Loader.add_constructor("tag:yaml.org,2002:int", _Loader.construct_bounded_int)
_Loader.add_constructor("tag:yaml.org,2002:float", _Loader.construct_bounded_float)

_LIBYAML = bool(getattr(yaml, "__with_libyaml__", False))


def _check_events(text: str, lim: YamlLimits, what: str) -> None:
    """Pass 1 over libyaml's events (iterative, C speed): depth, nodes with alias expansion, scalars."""
    depth = nodes = aliases = 0
    anchors: dict[str, int] = {}
    open_anchored: list[tuple[str | None, int]] = []

    def where(ev: Any) -> str:
        m = ev.start_mark
        return f"{what}: line {m.line + 1}" if m is not None else what

    for ev in yaml.parse(text, Loader=yaml.CSafeLoader):
        if isinstance(ev, yaml.AliasEvent):
            aliases += 1
            if aliases > lim.max_aliases:
                raise BoundedInputError(f"{where(ev)}: YAML alias *{ev.anchor} refused (at most {lim.max_aliases} "
                                        "aliases)")
            nodes += anchors.get(ev.anchor, 1)
        elif isinstance(ev, (yaml.ScalarEvent, yaml.SequenceStartEvent, yaml.MappingStartEvent)):
            nodes += 1
            if isinstance(ev, yaml.ScalarEvent):
                if len(ev.value) > lim.max_string_chars:
                    raise BoundedInputError(f"{where(ev)}: a value of {len(ev.value)} characters, more than "
                                            f"{lim.max_string_chars}")
                if ev.anchor:
                    anchors[ev.anchor] = 1
            else:
                depth += 1
                if depth > lim.max_depth:
                    raise BoundedInputError(f"{where(ev)}: nested deeper than {lim.max_depth} levels")
                open_anchored.append((ev.anchor, nodes))
        elif isinstance(ev, (yaml.SequenceEndEvent, yaml.MappingEndEvent)):
            depth -= 1
            anchor, start = open_anchored.pop()
            if anchor:
                anchors[anchor] = nodes - start + 1
        else:
            continue
        if nodes > lim.max_nodes:
            raise BoundedInputError(f"{where(ev)}: more than {lim.max_nodes} values (aliases count what they "
                                    "expand to)")


class _CLoader(_Bounded, yaml.CSafeLoader if _LIBYAML else yaml.SafeLoader):  # type: ignore[misc]
    """libyaml's composer with the bounded constructors (pass 2, after `_check_events`)."""

    def __init__(self, stream: str, limits: YamlLimits, what: str) -> None:
        super().__init__(stream)
        self.limits, self.what = limits, what


_CLoader.add_constructor("tag:yaml.org,2002:int", _CLoader.construct_bounded_int)
_CLoader.add_constructor("tag:yaml.org,2002:float", _CLoader.construct_bounded_float)


def load_yaml(data: bytes | str, limits: YamlLimits | None = None, what: str = "YAML") -> Any:
    """Parse one untrusted YAML document within ``limits``; only `BoundedInputError` is raised."""
    lim = limits if limits is not None else YamlLimits()
    with contained(what, lim.max_depth):
        text = bounded_text(data, lim.max_bytes, what)
        loader: yaml.SafeLoader
        try:
            if _LIBYAML:
                _check_events(text, lim, what)
                loader = _CLoader(text, lim, what)
            else:
                loader = _Loader(text, lim, what)
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark or exc.context_mark
            where = f"{what}: line {mark.line + 1} column {mark.column + 1}" if mark is not None else what
            if "nesting depth" in str(exc.problem):         # libyaml's own cap (1,000) came first
                raise BoundedInputError(f"{where}: nested deeper than {lim.max_depth} levels") from None
            raise BoundedInputError(f"{where}: not valid YAML ({exc.problem or exc.context})") from None
        except yaml.YAMLError as exc:
            raise BoundedInputError(f"{what}: not valid YAML ({exc})") from None
        try:
            return loader.get_single_data()
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark or exc.context_mark
            where = f"{what}: line {mark.line + 1} column {mark.column + 1}" if mark is not None else what
            raise BoundedInputError(f"{where}: not valid YAML ({exc.problem or exc.context})") from None
        except yaml.YAMLError as exc:
            raise BoundedInputError(f"{what}: not valid YAML ({exc})") from None
        finally:
            loader.dispose()
