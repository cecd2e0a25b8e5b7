"""The writer's lock of a sweep store (:mod:`.store`): one writer at a time.

The writer holds an exclusive ``flock`` on ``<store>.lock`` (beside the store, with its
pid, host, start time and command) from before the store is opened until the sweep ends.
The kernel releases it when the writer dies, however it dies, so a killed writer's lock
is stale and taken over; a second writer while the first runs is refused with
:class:`StoreLockedError` naming the first. Where ``fcntl`` is missing the lock file is
created exclusively (``O_EXCL``) and a lock whose process is gone from this host is stale.
"""
import datetime
import json
import os
import socket
import sys
import time

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None

__all__ = ["StoreLockedError", "WriterLock"]


class StoreLockedError(ValueError):
    """The store is being written by another sweep (its lock is held)."""


# --- the writer's lock ----------------------------------------------------------------------

def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


class WriterLock:
    """The exclusive lock of one store's writer (see the module's doc)."""

    def __init__(self, store):
        self.store = store
        self.path = os.path.realpath(store).rstrip(os.sep) + ".lock"
        self.fd = None
        #: The owner a killed writer left in the lock file (taken over), or None.
        self.stale = None

    def _info(self):
        return json.dumps(dict(pid=os.getpid(), host=socket.gethostname(),
                               since=datetime.datetime.now().isoformat(timespec="seconds"),
                               command=" ".join(sys.argv)[:200]))

    def _busy(self, owner):
        if owner:
            who = f"pid {owner.get('pid')} on host {owner.get('host')}, since {owner.get('since')}"
            if owner.get("command"):
                who += f": {owner['command']}"
        else:
            who = "a process that has not yet written its name"
        return (f"store: {self.store!r} is being written by another sweep ({who}); a store has one writer at "
                f"a time: wait for it to finish, or use another store (lock file {self.path!r})")

    def _open(self, flags):
        try:
            return os.open(self.path, flags, 0o644)
        except FileExistsError:
            raise
        except OSError as err:
            raise ValueError(f"store: cannot create the lock file {self.path!r} of {self.store!r}: "
                             f"{err.strerror}") from None

    def acquire(self):
        try:   # the store's parent directory, as zarr would make it
            os.makedirs(os.path.dirname(self.path), exist_ok=True)
        except OSError as err:
            raise ValueError(f"store: cannot create the directory of {self.store!r}: {err.strerror}") from None
        if fcntl is None:  # pragma: no cover - exercised through monkeypatching on POSIX
            return self._acquire_exclusive()
        while True:
            fd = self._open(os.O_RDWR | os.O_CREAT)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                owner = _owner(fd)
                for _ in range(50):   # the holder writes its name just after it takes the lock
                    if owner is not None:
                        break
                    time.sleep(0.01)
                    owner = _owner(fd)
                os.close(fd)
                raise StoreLockedError(self._busy(owner)) from None
            try:   # the previous owner may have removed the file between our open and flock
                st, here = os.fstat(fd), os.stat(self.path)
                same = (st.st_ino, st.st_dev) == (here.st_ino, here.st_dev)
            except FileNotFoundError:
                same = False
            if not same:
                os.close(fd)
                continue
            self.stale = _owner(fd)
            os.ftruncate(fd, 0)
            os.pwrite(fd, self._info().encode(), 0)
            self.fd = fd
            return

    def _acquire_exclusive(self):
        for _ in range(5):
            try:
                fd = self._open(os.O_WRONLY | os.O_CREAT | os.O_EXCL)
            except FileExistsError:
                try:
                    with open(self.path) as f:
                        owner = json.loads(f.read() or "{}")
                except (OSError, ValueError):
                    owner = {}
                if owner.get("host") == socket.gethostname() and isinstance(owner.get("pid"), int) \
                        and not _alive(owner["pid"]):
                    self.stale = owner
                    try:
                        os.unlink(self.path)
                    except FileNotFoundError:
                        pass
                    continue
                raise StoreLockedError(self._busy(owner)) from None
            os.write(fd, self._info().encode())
            self.fd = fd
            return
        raise StoreLockedError(self._busy({}))

    def release(self):
        if self.fd is None:
            return
        try:
            os.unlink(self.path)
        except FileNotFoundError:
            pass
        finally:
            os.close(self.fd)
            self.fd = None


def _owner(fd):
    try:
        text = os.pread(fd, 4096, 0).decode("utf-8", "replace")
        return json.loads(text) if text.strip() else None
    except (OSError, ValueError):
        return None
