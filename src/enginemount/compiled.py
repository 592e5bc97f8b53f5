"""Helpers for the compiled (numba) kernels, and the on-disk cache that keeps them fresh.

The cache
---------
Every kernel of the package is ``@njit(cache=True)``. numba's own cache locators stamp a
function's cache with its *own* source file only (older numba: that file's modification time
and size; numba 0.68: a hash of its contents), and key each entry on the function's own
bytecode. A kernel that calls, or inlines, functions of another module is compiled together
with them: ``model/rig.py``'s ``rhs`` carries the code of ``components/hydraulic_mount.py``'s
equations. Edit eq. (2) there and ``rig.rhs`` keeps loading its old machine code from the
cache, since neither ``rig.py`` nor ``rhs``'s bytecode changed, until someone deletes the
cache files. A validation test once passed on such stale code.

So this module installs :class:`PackageCacheLocator` at the front of numba's list of cache
locators. It takes over only functions whose source file lies inside this package (other numba
users' functions are located exactly as before), and stamps every one of them with one hash of
*all* the package's ``.py`` files (relative names and contents; read and hashed once per
process, a few milliseconds). Any edit to any source file of the package therefore invalidates
every cached kernel of the package at once: recompiling them all after an edit (the cold-cache
times of ``docs/performance.md``) is the price of never running stale code. Where the cache
lives is numba's usual choice: ``NUMBA_CACHE_DIR`` if set (and writable), else the
``__pycache__`` beside the source file when writable, else numba's user-wide cache directory.

The stamp's first 16 hex digits are also part of the cache files' names, so that two processes
running different sources (a run started before an edit beside one started after it) never
write the same index and data files; a function's files of other stamps are deleted when it is
decorated, so that old versions do not pile up.

The locator must be in place before any ``@njit(cache=True)`` of the package runs (numba picks
a function's locator when it is decorated), so every module defining kernels imports this one,
directly or through the package's modules it imports, before its first decorator.
``tests/integration/test_compiled_cache.py`` checks that every cached dispatcher of the
package uses it and that an edit to eq. (2) reaches ``rig.rhs``. Setting
``NUMBA_CACHE_LOCATOR_CLASSES`` replaces numba's list of locators, and with it this scheme.

Scratch space
-------------
:func:`stack_array` gives a right-hand side scratch space without a heap allocation: a
float64 array of a size fixed at compile time, on the stack of the compiled function that
calls it. Its contents start undefined and it must not outlive that call.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import re
from pathlib import Path
from typing import Any

from numba import carray, njit, types
from numba.core import caching, cgutils, config
from numba.extending import intrinsic
from numba.misc.appdirs import AppDirs

#: The package's directory (this module lies at its top).
PACKAGE_ROOT = os.path.dirname(os.path.realpath(__file__))
#: Hex digits of the stamp in the cache files' names.
_NAME_STAMP = 16


def source_stamp(root: str | os.PathLike[str]) -> str:
    """SHA-256 of every ``.py`` file under ``root``: relative POSIX names and contents, sorted."""
    root_path = Path(root)
    files: list[Path] = []
    for directory, subdirectories, names in os.walk(root_path):
        subdirectories[:] = [d for d in subdirectories if d != "__pycache__"]
        files.extend(Path(directory, name) for name in names if name.endswith(".py"))
    digest = hashlib.sha256()
    for path in sorted(files, key=lambda p: p.relative_to(root_path).as_posix()):
        name = path.relative_to(root_path).as_posix().encode()
        content = path.read_bytes()
        # lengths first, so that no two different trees give the same byte stream
        digest.update(b"%d:%d:" % (len(name), len(content)))
        digest.update(name)
        digest.update(content)
    return digest.hexdigest()


@functools.cache
def package_stamp() -> tuple[str, str]:
    """The source stamp of every cached kernel of the package (computed once per process).

    Tagged so that it can never equal one of numba's own stamps in a shared index file.
    """
    return ("enginemount-sources", source_stamp(PACKAGE_ROOT))


def _inside_package(py_file: str) -> bool:
    return os.path.realpath(py_file).startswith(PACKAGE_ROOT + os.sep)


class PackageCacheLocator(caching._CacheLocator):
    """numba cache locator for the package's functions, stamped by :func:`package_stamp`.

    The stamp is also part of the cache files' names (through the disambiguator), so that two
    processes running different sources never write the same files; the files of other stamps
    are removed when a function is located.
    """

    def __init__(self, py_func: Any, py_file: str, cache_path: str) -> None:
        self._py_func = py_func
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = cache_path

    def get_cache_path(self) -> str:
        return self._cache_path

    def get_source_stamp(self) -> tuple[str, str]:
        return package_stamp()

    def get_disambiguator(self) -> str:
        return f"{self._lineno}.{package_stamp()[1][:_NAME_STAMP]}"

    @classmethod
    def candidate_paths(cls, py_file: str) -> list[str]:
        """Cache directories in order of preference (numba's own order)."""
        subpath = cls.get_suitable_cache_subpath(py_file)
        cache_dir = config.CACHE_DIR  # type: ignore[attr-defined]  # set at import from NUMBA_CACHE_DIR
        paths = [os.path.join(cache_dir, subpath)] if cache_dir else []
        paths.append(os.path.join(os.path.dirname(py_file), "__pycache__"))
        paths.append(os.path.join(AppDirs(appname="numba", appauthor=False).user_cache_dir, subpath))
        return paths

    def remove_other_stamps(self) -> None:
        """Delete this function's cache files written under another stamp (older sources)."""
        # numba names them <module>.<qualname>-<disambiguator>.py<version>[.<n>].nbi/.nbc
        module = os.path.splitext(os.path.basename(self._py_file))[0]
        qualname = getattr(self._py_func, "__qualname__", self._py_func.__name__)
        prefix = re.escape(f"{module}.{qualname}".replace("<", "").replace(">", ""))
        pattern = re.compile(prefix + rf"-\d+\.([0-9a-f]{{{_NAME_STAMP}}})\.py\d.*\.nb[ic]")
        current = package_stamp()[1][:_NAME_STAMP]
        for name in os.listdir(self._cache_path):
            match = pattern.fullmatch(name)
            if match and match.group(1) != current:
                with contextlib.suppress(OSError):  # another process may have removed it
                    os.remove(os.path.join(self._cache_path, name))

    @classmethod
    def from_function(cls, py_func: Any, py_file: str) -> PackageCacheLocator | None:
        if not (os.path.isfile(py_file) and _inside_package(py_file)):
            return None  # not ours: numba's own locators take it
        for path in cls.candidate_paths(py_file):
            locator = cls(py_func, py_file, path)
            try:
                locator.ensure_cache_path()
                locator.remove_other_stamps()
            except OSError:
                continue  # not writable: try the next one
            return locator
        return None


def _install() -> None:
    impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl  # type: ignore[attr-defined]  # older numba
    classes = impl._locator_classes
    if PackageCacheLocator not in classes:
        classes.insert(0, PackageCacheLocator)


_install()


@intrinsic
def _stack_pointer(typingctx, size):
    """A pointer to ``size`` float64 allocated once in the calling function's entry block."""
    if not isinstance(size, types.IntegerLiteral):
        return None
    count = size.literal_value

    def codegen(context, builder, signature, args):
        return cgutils.alloca_once(builder, context.get_value_type(types.float64), size=count)

    return types.CPointer(types.float64)(size), codegen


@njit(cache=True, inline="always")
def stack_array(size):
    """A float64 array of ``size`` elements on the stack; ``size`` must be a compile-time constant."""
    return carray(_stack_pointer(size), size)  # type: ignore[call-arg]  # numba passes typingctx itself


#: Offsets and counts are masked with this (a no-op for any real size) so that the compiler
#: knows they are non-negative: an index it cannot prove non-negative gets numba's wrap-around
#: handling for negative indices, which costs a compare and a select per access and blocks
#: vectorisation.
_NON_NEGATIVE = (1 << 40) - 1


@njit(cache=True, inline="always")
def non_negative(k):
    """``k`` (an offset or count, known to be >= 0) in a form the compiler can prove >= 0."""
    return k & _NON_NEGATIVE
