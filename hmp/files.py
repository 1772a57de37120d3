"""Reading the files of a run directory without running anything they hold (issue 27).

A run directory can come from anyone, so nothing hmp reads from it may unpickle code. hmp stores
tensors, NumPy arrays, plain numbers and JSON only, and reads them here:

- :func:`load_tensors`: ``torch.load(weights_only=True)``, which unpickles tensors, plain containers and
  numbers and refuses every other global. A refused file is named with the globals it asks for (read
  with ``torch.serialization.get_unsafe_globals_in_checkpoint``, which executes nothing).
- :func:`load_arrays` / :func:`load_array`: ``np.load(allow_pickle=False)``: an object array (a pickle
  inside an ``.npy``) is refused.
- :func:`load_json`.

Each raises :class:`UnsafeOrCorruptFile` (a ``ValueError``) with one line: the file and why. Callers wrap
it in their own error (``CheckpointError``, ``PolicyError``, ...). This module imports torch only inside
:func:`load_tensors`, so every layer may use it.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any, BinaryIO, Callable

import numpy as np


class UnsafeOrCorruptFile(ValueError):
    """A file that is missing, truncated, foreign, or holds pickled objects hmp refuses to load."""


def one_line(exc: BaseException) -> str:
    """``Type: first line of the message``: library errors (torch's above all) run to paragraphs."""
    text = str(exc).strip().splitlines()
    if not text and isinstance(exc, EOFError):  # torch's and pickle's truncated file says nothing more
        text = ["the file ends before its data does (truncated)"]
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def _require(path: Path) -> Path:
    if not path.is_file():
        raise UnsafeOrCorruptFile(f"{path}: not found")
    return path


def unsafe_globals(path: str | os.PathLike) -> list[str]:
    """The globals a torch file's pickle asks for beyond tensors and plain data (nothing is executed)."""
    from torch.serialization import get_unsafe_globals_in_checkpoint

    try:
        return sorted(get_unsafe_globals_in_checkpoint(str(path)))
    except Exception:  # not a zip at all: torch.load has said why already
        return []


def load_tensors(path: str | os.PathLike) -> Any:
    """A ``torch.save`` file of tensors, plain containers and numbers, read with ``weights_only=True``."""
    import pickle

    import torch

    path = _require(Path(path))
    try:
        return torch.load(path, weights_only=True, map_location="cpu")
    except pickle.UnpicklingError as exc:
        found = unsafe_globals(path)
        if found:
            raise UnsafeOrCorruptFile(f"{path}: refused: it holds pickled objects, not only tensors and numbers "
                                      f"({', '.join(found[:4])}{', ...' if len(found) > 4 else ''}); hmp never "
                                      "unpickles code from a run directory") from None
        raise UnsafeOrCorruptFile(f"{path}: corrupt ({one_line(exc)})") from None
    except Exception as exc:  # truncated zip, foreign file, ...
        raise UnsafeOrCorruptFile(f"{path}: corrupt ({one_line(exc)})") from None


def load_arrays(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Every array of an ``.npz`` archive, read with ``allow_pickle=False`` (object arrays are refused)."""
    path = _require(Path(path))
    try:
        with np.load(path, allow_pickle=False) as z:
            if not isinstance(z, np.lib.npyio.NpzFile):
                raise UnsafeOrCorruptFile(f"{path}: not an .npz archive")
            return {k: z[k] for k in z.files}
    except UnsafeOrCorruptFile:
        raise
    except Exception as exc:
        raise UnsafeOrCorruptFile(f"{path}: corrupt or refused ({one_line(exc)})") from None


def load_array(path: str | os.PathLike) -> np.ndarray:
    """One ``.npy`` array, read with ``allow_pickle=False``."""
    path = _require(Path(path))
    try:
        out = np.load(path, allow_pickle=False)
    except Exception as exc:
        raise UnsafeOrCorruptFile(f"{path}: corrupt or refused ({one_line(exc)})") from None
    if not isinstance(out, np.ndarray):
        out.close()
        raise UnsafeOrCorruptFile(f"{path}: not an .npy array")
    return out


def load_json(path: str | os.PathLike) -> Any:
    path = _require(Path(path))
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as exc:  # JSONDecodeError and UnicodeDecodeError are ValueErrors
        raise UnsafeOrCorruptFile(f"{path}: corrupt ({one_line(exc)})") from None


def atomic_write(path: str | os.PathLike, write: Callable[[BinaryIO], None]) -> None:
    """``write(f)`` into a temporary file in ``path``'s directory, fsync, then rename it over ``path``: a
    reader sees the old file or the whole new one, never a part (a kill leaves no temporary file behind
    but on a crash of the machine)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_savez(path: str | os.PathLike, arrays: dict[str, np.ndarray], compressed: bool = False) -> None:
    """``np.savez`` (or ``np.savez_compressed``) of ``arrays`` to ``path``, atomically (:func:`atomic_write`)."""
    save = np.savez_compressed if compressed else np.savez
    atomic_write(path, lambda f: save(f, **arrays))


__all__ = ["UnsafeOrCorruptFile", "atomic_savez", "atomic_write", "load_array", "load_arrays", "load_json", "load_tensors",
           "one_line", "unsafe_globals"]
