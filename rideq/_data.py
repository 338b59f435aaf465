"""Location of the data files shipped with rideq.

In an installed wheel the top-level ``data/`` folder is packaged as
``rideq/data``; in a source checkout it is read from the repository.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["data_dir", "resolve_data_file", "read_toml"]


def data_dir(*parts: str) -> Path:
    """Path of a folder or file inside rideq's data directory."""
    here = Path(__file__).resolve().parent
    for base in (here / "data", here.parent / "data"):
        if base.is_dir():
            return base.joinpath(*parts)
    raise FileNotFoundError("rideq data directory not found (broken installation?)")


def resolve_data_file(
    name_or_path, folder: str, kind: str, available, plural: str | None = None
) -> Path:
    """The file for a shipped name (``data/<folder>/<name>.toml``) or a user path.

    ``kind`` names the thing in messages ("vehicle", "modal carbody");
    ``available()`` lists the shipped names for the unknown-name error.
    Raises :class:`rideq.errors.InputError`.
    """
    from .errors import InputError

    s = str(name_or_path)
    p = Path(s)
    if p.suffix == ".toml" or p.exists() or "/" in s or "\\" in s:
        if not p.is_file():
            raise InputError(f"{kind} file not found: {s}")
        return p
    path = data_dir(folder, f"{s}.toml")
    if not path.is_file():
        raise InputError(
            f"unknown {kind} {s!r}; available {plural or kind + 's'}: {', '.join(available())}"
        )
    return path


def read_toml(path: Path, kind: str) -> dict:
    """Parse a TOML data file; InputError naming the file on a syntax or read error."""
    import tomllib

    from ._fileio import input_path
    from .errors import InputError

    try:
        return tomllib.loads(input_path(path, f"{kind} file").read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: invalid TOML: {exc}") from None
    except RecursionError:  # e.g. x = [[[...]]] thousands deep
        raise InputError(f"{path}: invalid TOML: arrays or tables nested too deeply") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read {kind} file: {exc}") from None
