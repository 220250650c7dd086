"""Read-only LMDB environments shared by their readers, one per release files per process.

py-lmdb refuses a second environment on the same *files* (the device and inode of ``data.mdb``
and ``lock.mdb``) while one is open in the process — one inherited across ``fork`` included. So:

- every reader of one LMDB in a process shares one environment (:class:`LmdbReader`), counted;
  the environment is closed when its last reader closes or is garbage-collected, never kept for
  the life of the process;
- a forked child (a DataLoader worker, whoever forks it) drops every environment it inherited
  (``os.register_at_fork``) and opens its own on its first read; the parent's stay open.
"""

from __future__ import annotations

import os
import threading
import weakref

__all__ = ["LmdbReader", "open_lmdb_environments", "close_lmdb_environments"]

_LOCK = threading.Lock()
# (device, inode) of data.mdb → [environment, number of readers holding it], this process's only
_SHARED: dict[tuple, list] = {}


def _files_key(path: str) -> tuple:
    """The identity py-lmdb refuses twice: ``data.mdb``'s device and inode (the path where the
    filesystem gives none)."""
    st = os.stat(os.path.join(path, "data.mdb"))
    return (st.st_dev, st.st_ino) if st.st_ino else (os.path.realpath(path),)


def _open(path: str):
    """A new read-only environment on ``path``, refused when ``data.mdb`` is shorter than its
    pages (a truncated file would be memory-mapped and crash the process with SIGBUS on read)."""
    import lmdb

    try:
        env = lmdb.open(path, readonly=True, lock=False, readahead=False, meminit=False)
    except lmdb.Error as err:
        raise ValueError(f"{path} is not a readable LMDB ({err}).") from err
    need = (env.info()["last_pgno"] + 1) * env.stat()["psize"]
    size = os.path.getsize(os.path.join(path, "data.mdb"))
    if size < need:
        env.close()
        raise ValueError(f"{path}/data.mdb is truncated: {size} bytes, its pages need {need}. Copy or unpack the LMDB again.")
    return env


def _acquire(path: str) -> tuple:
    """(key, entry) of ``path``: the shared ``[environment, readers]``, its count raised by one."""
    try:
        key = _files_key(path)
    except OSError as err:
        raise ValueError(f"{path} is not a readable LMDB ({err}).") from err
    with _LOCK:
        entry = _SHARED.get(key)
        if entry is None:
            entry = _SHARED[key] = [_open(path), 0]
        entry[1] += 1
        return key, entry


def _release(key: tuple, entry: list, pid: int) -> None:
    """One reader of ``entry`` gone (in the process ``pid`` that acquired it): the environment
    closes with its last reader. Nothing where the entry is no longer the shared one (closed by
    :func:`close_lmdb_environments`, or inherited across a fork)."""
    if pid != os.getpid():
        return
    with _LOCK:
        if _SHARED.get(key) is not entry:
            return
        entry[1] -= 1
        if entry[1] <= 0:
            del _SHARED[key]
            entry[0].close()


def _drop_inherited() -> None:
    """In a forked child: close every environment inherited from the parent (the child's copies
    of the mapping and descriptors only), so that its readers open their own."""
    global _LOCK
    _LOCK = threading.Lock()  # a lock held by another thread of the parent at the fork stays held in the child
    for env, _ in _SHARED.values():
        try:
            env.close()
        except Exception:  # noqa: BLE001 — an environment the parent was closing at the fork
            pass
    _SHARED.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_drop_inherited)


def open_lmdb_environments() -> int:
    """How many LMDB environments this process holds open (one per release files)."""
    return len(_SHARED)


def close_lmdb_environments() -> None:
    """Close every environment this process holds; their readers reopen on their next read. Not
    needed before forking (a child drops what it inherits); kept for a caller that wants the
    mappings gone now."""
    with _LOCK:
        entries = list(_SHARED.values())
        _SHARED.clear()
    for env, _ in entries:
        env.close()


class LmdbReader:
    """A reader of one read-only LMDB: opens (or shares) the process's environment on its first
    read, holds it until :meth:`close` or its own garbage collection, and reopens in a forked or
    spawned child. Picklable (a spawned DataLoader worker gets a closed reader).

    Parameters
    ----------
    path : str
        The LMDB folder (holding ``data.mdb``).
    """

    def __init__(self, path: str):
        self.path = path
        self._held = None  # (key, shared entry, pid) while this reader holds the environment
        self._finalizer = None

    def __getstate__(self):
        return {"path": self.path}

    def __setstate__(self, state):
        self.__init__(state["path"])

    def _env(self):
        held = self._held
        if held is not None and held[2] == os.getpid() and _SHARED.get(held[0]) is held[1]:
            return held[1][0]
        self._held = None  # inherited across a fork, or closed by close_lmdb_environments
        if self._finalizer is not None:
            self._finalizer.detach()
        key, entry = _acquire(self.path)
        pid = os.getpid()
        self._held = (key, entry, pid)
        self._finalizer = weakref.finalize(self, _release, key, entry, pid)
        return entry[0]

    def close(self) -> None:
        """Let go of the environment (closed when no other reader of the files holds it)."""
        if self._finalizer is not None:
            self._finalizer()  # runs _release once
            self._finalizer = None
        self._held = None

    def keys(self) -> set:
        """Every key stored in the LMDB."""
        with self._env().begin(buffers=False) as txn:
            return {bytes(k).decode("utf8") for k in txn.cursor().iternext(keys=True, values=False)}

    def get(self, key: str) -> bytes:
        """The value stored under ``key``.

        Raises
        ------
        KeyError
            No such key (the message names the LMDB).
        ValueError
            The LMDB is truncated or corrupt.
        """
        import lmdb

        try:
            with self._env().begin(buffers=False) as txn:
                data = txn.get(key.encode("utf8"))
        except lmdb.Error as err:
            raise ValueError(f"{self.path}: reading {key!r} failed, the LMDB is truncated or corrupt ({err}).") from err
        if data is None:
            raise KeyError(f"{self.path} has no image for key {key!r} (listed in viewID2quat.pkl).")
        return data
