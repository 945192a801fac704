"""One way to read a config a user wrote: a file (YAML or JSON) into a pydantic model.

Every config a user can write (reach options, gains, experiment options, object mappings,
task files, backend parameters, hardware files) is a pydantic model; these helpers read the
file and turn a :class:`pydantic.ValidationError` into one line that names the key, the
problem and where it is, raised as the caller's :class:`~mantagrid.errors.ConfigError`
subclass. Pure (pydantic, pyyaml, json); no I/O beyond reading the named file.
"""

from __future__ import annotations

import json
from collections.abc import Collection, Mapping
from pathlib import Path
from typing import Annotated, Any, ClassVar, TypeVar

from pydantic import (
    BaseModel,
    ConfigDict,
    SerializerFunctionWrapHandler,
    Strict,
    ValidationError,
    model_serializer,
)

from mantagrid.errors import ConfigError

Model = TypeVar("Model", bound=BaseModel)

Number = Annotated[float, Strict()]
"""A number in a config: an int or a float, never a boolean (pydantic's lax mode reads
``true`` as 1) or a string."""
Integer = Annotated[int, Strict()]
"""An integer in a config: never a boolean, a float or a string."""


class ConfigModel(BaseModel):
    """Base of the configs a user writes: unknown keys refused, values frozen, numbers
    finite, and a bad
    value raised as :class:`~mantagrid.errors.ConfigError` naming the key (also when the
    model is built in Python, not read from a file)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    omitted_when_none: ClassVar[frozenset[str]] = frozenset()
    """Optional keys left out of the dumps while they are None: a key added with a neutral
    default leaves the dumps of the configs that do not set it as they were (and so the
    hashes that key stored experiment rows)."""

    @model_serializer(mode="wrap")
    def _omit_unset_options(self, handler: SerializerFunctionWrapHandler) -> Any:
        data = handler(self)
        if self.omitted_when_none and isinstance(data, dict):
            for key in self.omitted_when_none:
                if key in data and data[key] is None:
                    del data[key]
        return data

    def __init__(self, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            raise ConfigKeysError(type(self).__name__, validation_problems(exc)) from None

    def to_dict(self) -> dict[str, Any]:
        """Plain values for a run folder's config."""
        return self.model_dump(mode="json")


def location(loc: tuple[int | str, ...], indexed: Collection[str] = ()) -> str:
    """A pydantic error location as ``key.sub[2].leaf``; the keys of a mapping under a name
    in ``indexed`` are written as indices too (``axes[0]``)."""
    text = ""
    for i, part in enumerate(loc):
        if isinstance(part, int) or (i > 0 and loc[i - 1] in indexed):
            text += f"[{part}]"
        else:
            text += ("." if text else "") + str(part)
    return text


class ConfigKeysError(ConfigError):
    """A config model refused its values: ``problems`` holds (key, problem) pairs."""

    def __init__(self, source: str, problems: list[tuple[str, str]]) -> None:
        self.problems = problems
        super().__init__(f"{source}: " + "; ".join(_join(k, m) for k, m in problems))


def _join(key: str, message: str) -> str:
    return f"{key}: {message}" if key else message


def validation_problems(
    error: ValidationError, indexed: Collection[str] = ()
) -> list[tuple[str, str]]:
    """(key, problem) for every error; a nested config model's own problems are kept, with
    the outer key in front."""
    problems: list[tuple[str, str]] = []
    for item in error.errors(include_url=False):
        loc = tuple(p for p in item["loc"] if not str(p).startswith("function-"))
        where = location(loc, indexed)
        inner = item.get("ctx", {}).get("error")
        if isinstance(inner, ConfigKeysError):
            for key, message in inner.problems:
                problems.append((".".join(p for p in (where, key) if p), message))
            continue
        message = str(item["msg"]).removeprefix("Value error, ")
        if item["type"] == "extra_forbidden":
            message = "unknown key (misspelt, or in the wrong section?)"
        problems.append((where, message))
    return problems


def describe_validation_error(
    error: ValidationError, source: str, indexed: Collection[str] = (), prefix: str = ""
) -> str:
    """``source: key: problem; other.key: problem`` (each key after ``prefix``)."""
    problems = validation_problems(error, indexed)
    return f"{source}: " + "; ".join(
        _join(".".join(p for p in (prefix, k) if p), m) for k, m in problems
    )


def validate(
    model: type[Model],
    data: Any,
    source: str,
    error: type[ConfigError] = ConfigError,
) -> Model:
    """``data`` (a mapping) validated as ``model``; ``error`` naming the bad key otherwise."""
    if not isinstance(data, Mapping):
        raise error(f"{source}: expected a mapping of keys, got {type(data).__name__}")
    try:
        return model.model_validate(dict(data))
    except ValidationError as exc:
        raise error(describe_validation_error(exc, source)) from None
    except ConfigKeysError as exc:  # a ConfigModel built through its __init__
        raise error(f"{source}: " + "; ".join(_join(k, m) for k, m in exc.problems)) from None


MAX_DEPTH = 64
"""How deep lists and mappings may nest in a config file (configs need a handful)."""


def read_text(path: str | Path, what: str, error: type[ConfigError] = ConfigError) -> str:
    """The UTF-8 text of ``path``; ``error`` if it cannot be read or is not UTF-8."""
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise error(
            f"{what} {path} is not UTF-8 text (byte {exc.start}): save it as UTF-8"
        ) from None
    except OSError as exc:
        raise error(f"cannot read {what} {path}: {exc.strerror or exc}") from None


def _too_deep(data: Any, limit: int = MAX_DEPTH) -> bool:
    """Whether lists and mappings nest more than ``limit`` levels in ``data`` (iterative)."""
    stack: list[tuple[Any, int]] = [(data, 0)]
    while stack:
        value, depth = stack.pop()
        if isinstance(value, (list, dict)):
            if depth >= limit:
                return True
            items = value.values() if isinstance(value, dict) else value
            stack.extend((item, depth + 1) for item in items)
    return False


def _decoded(data: Any, path: Path, what: str, error: type[ConfigError]) -> Any:
    if _too_deep(data):
        raise _nested_too_deeply(path, what, error)
    return data


def _nested_too_deeply(path: Path, what: str, error: type[ConfigError]) -> ConfigError:
    return error(
        f"{what} {path} is nested too deeply (lists or mappings more than {MAX_DEPTH} "
        "levels inside one another)"
    )


def _number_too_long(
    exc: ValueError, path: Path, what: str, fmt: str, error: type[ConfigError]
) -> ConfigError:
    """The one-line error for a number of too many digits; ``exc`` again if it is not that."""
    import sys

    if "integer string conversion" not in str(exc):
        raise exc
    return error(
        f"{what} {path} is not valid {fmt}: a number has more than "
        f"{sys.get_int_max_str_digits()} digits"
    )


def _yaml_loader() -> type[Any]:
    """PyYAML's safe loader, refusing a key given twice in one mapping (PyYAML keeps the
    last silently)."""
    import yaml

    class UniqueKeyLoader(yaml.SafeLoader):
        def construct_mapping(self, node: Any, deep: bool = False) -> dict[Any, Any]:
            seen: set[Any] = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=deep)
                try:
                    repeated = key in seen
                    seen.add(key)
                except TypeError:  # an unhashable key: PyYAML's own error follows
                    continue
                if repeated:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"key {key!r} is given twice", key_node.start_mark
                    )
            return super().construct_mapping(node, deep)

    return UniqueKeyLoader


def read_yaml(path: str | Path, what: str, error: type[ConfigError] = ConfigError) -> Any:
    """The decoded YAML of ``path``; ``error`` naming line and column if it is not YAML,
    if a mapping gives a key twice, or if it nests more than :data:`MAX_DEPTH` levels."""
    import yaml

    path = Path(path)
    text = read_text(path, what, error)
    try:
        data = yaml.load(text, Loader=_yaml_loader())
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        problem = " ".join(part for part in (exc.problem, exc.context) if part) or str(exc)
        raise error(f"{what} {path} is not valid YAML{where}: {problem}") from None
    except yaml.YAMLError as exc:
        raise error(f"{what} {path} is not valid YAML: {exc}") from None
    except RecursionError:
        raise _nested_too_deeply(path, what, error) from None
    except ValueError as exc:
        raise _number_too_long(exc, path, what, "YAML", error) from None
    return _decoded(data, path, what, error)


class _DuplicateKey(Exception):
    def __init__(self, key: str) -> None:
        super().__init__(key)
        self.key = key


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(key)
        out[key] = value
    return out


def read_json(path: str | Path, what: str, error: type[ConfigError] = ConfigError) -> Any:
    """The decoded JSON of ``path``; ``error`` naming line and column if it is not JSON,
    if an object gives a key twice, or if it nests more than :data:`MAX_DEPTH` levels."""
    path = Path(path)
    text = read_text(path, what, error)
    try:
        data = json.loads(text, object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as exc:
        raise error(
            f"{what} {path} is not valid JSON: {exc.msg} (line {exc.lineno}, column {exc.colno})"
        ) from None
    except _DuplicateKey as exc:
        raise error(f"{what} {path} is not valid JSON: key {exc.key!r} is given twice") from None
    except RecursionError:
        raise _nested_too_deeply(path, what, error) from None
    except ValueError as exc:
        raise _number_too_long(exc, path, what, "JSON", error) from None
    return _decoded(data, path, what, error)
