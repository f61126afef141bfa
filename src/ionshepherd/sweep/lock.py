"""The lock of a sweep store, ``STORE/_sweep.lock``: one run at a time writes a store.

A ``--resume`` started while the first run still wrote used to run the missing cases a second time,
side by side with the first run (half the rows of a large map duplicated, both runs exiting 0).  The
run that writes a store now holds its lock (:class:`StoreLock`, taken by
:meth:`ionshepherd.sweep.store.SweepStore.open_for`); another run is refused with one line naming
the owner, and the lock of a run that was killed (SIGKILL, a crash, a power cut) is found stale and
taken over.  The standard library only.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import socket
import time
import uuid
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

from ..errors import IonShepherdError

__all__ = ["StoreLock"]


def _boot_id() -> str | None:
    """This machine's boot id (Linux), so that a lock written before a restart is known stale."""
    try:
        return Path("/proc/sys/kernel/random/boot_id").read_text().strip() or None
    except OSError:
        return None


def _proc_stat(pid: int) -> tuple[str, int] | None:
    """``(state, start time)`` of process ``pid`` (Linux ``/proc/PID/stat``, fields 3 and 22: ``"Z"`` for a
    process that has exited and not been reaped; clock ticks since boot), or None where it cannot be read."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
        fields = text[text.rindex(")") + 2:].split()
        return fields[0], int(fields[19])
    except (OSError, ValueError, IndexError):
        return None


def _process_start(pid: int) -> int | None:
    """The start time of process ``pid`` (``/proc/PID/stat``), or None: with the pid it names one process,
    not a later one given the same pid."""
    st = _proc_stat(pid)
    return None if st is None else st[1]


class StoreLock:
    """``STORE/_sweep.lock``: the run that writes a sweep store holds it (one at a time).

    The lock file is JSON: the owner's ``pid``, ``host``, ``started`` (UTC, ISO 8601), and, to tell a
    live owner from a pid reused after it died, the process's start time and the machine's boot id
    (Linux).  It is created exclusively (a complete temporary file hard-linked onto the name, which
    fails if the name exists; ``os.open(O_CREAT | O_EXCL)`` where hard links are not supported), so two
    runs can never both hold it.  Its leading underscore makes pyarrow and pandas skip it.

    A lock is *stale*, and taken over with one log line, when its owner is gone: on this host its
    pid is dead (``os.kill(pid, 0)`` raises ProcessLookupError), is another process now, or the
    machine restarted since; on another host (which this one cannot ask), when the lock has not been
    touched for :attr:`STALE_AFTER_S` (the owner touches it after every part file it writes).
    """

    NAME = "_sweep.lock"
    #: Seconds without activity after which a lock of another host is taken to be stale (a day: a
    #: batch never takes that long, and a sweep writes after every batch).
    STALE_AFTER_S = 24 * 3600.0
    #: Seconds after which a lock file that cannot be read (a disk fault, or a run killed while it
    #: created the lock without hard links) is stale.
    UNREADABLE_STALE_S = 60.0

    def __init__(self, store: str | os.PathLike):
        self.store = Path(store)
        self.path = self.store / self.NAME
        self.token: str | None = None  # set while this object holds the lock

    # -- reading -------------------------------------------------------------------------------
    def read(self) -> tuple[dict | None, bytes, float] | None:
        """``(info, raw bytes, mtime)`` of the lock file, ``info`` None if it is not a lock's JSON;
        None when there is no lock."""
        try:
            raw = self.path.read_bytes()
            mtime = self.path.stat().st_mtime
        except FileNotFoundError:
            return None
        except OSError as exc:
            raise IonShepherdError(f"{self.path}: cannot read the store's lock ({exc.strerror or exc}); "
                                   "check the folder's permissions") from None
        try:
            info = json.loads(raw.decode("utf-8"))
            if not isinstance(info, dict) or not isinstance(info.get("pid"), int):
                info = None
        except (UnicodeDecodeError, ValueError):
            info = None
        return info, raw, mtime

    @classmethod
    def describe(cls, info: dict | None) -> str:
        """``pid 1234 on host X, started 2026-12-16T05:40:04+00:00`` (the lock's owner)."""
        if info is None:
            return "an unreadable lock file"
        return f"pid {info.get('pid')} on host {info.get('host', '?')}, started {info.get('started', '?')}"

    def stale_reason(self, info: dict | None, mtime: float) -> str | None:
        """Why the lock ``info`` (file modified at ``mtime``) is stale, or None if its owner may be alive."""
        age_s = time.time() - mtime
        if info is None:
            return (f"it cannot be read and is {age_s:.0f} s old" if age_s > self.UNREADABLE_STALE_S else None)
        pid = info["pid"]
        if info.get("host") != socket.gethostname():
            if age_s > self.STALE_AFTER_S:
                return f"another host's lock, untouched for {age_s / 3600:.1f} h"
            return None
        boot = _boot_id()
        if info.get("boot_id") and boot and info["boot_id"] != boot:
            return "the machine has restarted since"
        if pid <= 0:
            return f"pid {pid} is not a process"
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return f"process {pid} is gone"
        except PermissionError:  # alive, another user's
            pass
        except (OverflowError, ValueError):
            return f"pid {pid} is not a process"
        st = _proc_stat(pid)
        if st is not None and st[0] in ("Z", "X"):  # exited (SIGKILL), not yet reaped by its parent
            return f"process {pid} has exited"
        if info.get("process_start") is not None and st is not None and st[1] != info["process_start"]:
            return f"pid {pid} is now another process"
        return None

    def busy_message(self, info: dict | None, mtime: float) -> str:
        if info is None:
            return (f"{self.store}: its lock {self.NAME} is being created or is damaged; wait a minute, or delete "
                    f"{self.path} if no sweep runs on this store")
        msg = f"{self.store}: another sweep ({self.describe(info)}) is writing this store; wait for it or stop it"
        if info.get("host") != socket.gethostname():
            msg += (f" (this host cannot check a process of host {info.get('host')}; its lock is taken over after "
                    f"{self.STALE_AFTER_S / 3600:g} h without activity, or delete {self.path} if it no longer runs)")
        return msg

    def check(self) -> None:
        """Refuse (:class:`IonShepherdError`) if a live run holds the lock; write nothing."""
        got = self.read()
        if got is not None and self.stale_reason(got[0], got[2]) is None:
            raise IonShepherdError(self.busy_message(got[0], got[2]))

    # -- holding -------------------------------------------------------------------------------
    def acquire(self, log: Callable[[str], None] | None = None) -> "StoreLock":
        """Take the lock (the store folder must exist); a stale one is taken over with one ``log`` line.

        Raises
        ------
        IonShepherdError
            If a live run holds it.
        """
        if self.token is not None:
            raise IonShepherdError(f"{self.path}: this run holds the lock already")
        for _ in range(8):
            token = uuid.uuid4().hex
            if self._create(token):
                self.token = token
                return self
            got = self.read()
            if got is None:  # released meanwhile: try again
                continue
            info, raw, mtime = got
            why = self.stale_reason(info, mtime)
            if why is None:
                raise IonShepherdError(self.busy_message(info, mtime))
            if self._remove_if(raw) and log is not None:
                log(f"{self.store}: took over the stale lock of a sweep that no longer runs "
                    f"({self.describe(info)}: {why})")
        raise IonShepherdError(f"{self.path}: could not take the store's lock (other runs keep taking it); "
                               "wait for them, or stop them")

    def _create(self, token: str) -> bool:
        """Create the lock file with this process's details, exclusively; False if it exists."""
        info = {"pid": os.getpid(), "host": socket.gethostname(),
                "started": datetime.now(timezone.utc).isoformat(timespec="seconds"),
                "process_start": _process_start(os.getpid()), "boot_id": _boot_id(), "token": token}
        data = (json.dumps(info, indent=1) + "\n").encode("utf-8")
        tmp = self.store / f".{self.NAME}.{token}.tmp"
        try:
            try:
                with open(tmp, "xb") as fh:
                    fh.write(data)
                    fh.flush()
                    os.fsync(fh.fileno())
                os.link(tmp, self.path)  # atomic and exclusive: the lock appears complete or not at all
                return True
            except FileExistsError:
                return False
            except OSError as exc:
                if exc.errno not in (errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EXDEV, errno.ENOSYS):
                    raise
            # a filesystem without hard links: O_EXCL (for the instant before the write, the file is empty)
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                return False
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            return True
        except OSError as exc:
            raise IonShepherdError(f"{self.path}: cannot create the store's lock ({exc.strerror or exc}); "
                                   "check that the folder is writable") from None
        finally:
            with contextlib.suppress(OSError):
                tmp.unlink()

    def _remove_if(self, raw: bytes) -> bool:
        """Remove the lock file if it still holds ``raw`` (the stale lock judged), without ever removing
        a lock another run has just created in its place; True if removed."""
        aside = self.store / f"{self.NAME}.stale-{uuid.uuid4().hex[:12]}"  # "_..." too: pyarrow skips it
        try:
            os.rename(self.path, aside)
        except FileNotFoundError:
            return False
        try:
            if aside.read_bytes() == raw:
                return True
            with contextlib.suppress(FileExistsError):  # a new run's lock, taken by mistake: put it back
                os.link(aside, self.path)
            return False
        finally:
            with contextlib.suppress(OSError):
                aside.unlink()

    def owned(self) -> bool:
        """True if this object holds the lock and the lock file is still its own."""
        if self.token is None:
            return False
        got = self.read()
        return got is not None and got[0] is not None and got[0].get("token") == self.token

    def refresh(self) -> None:
        """Touch the lock (another host judges it by its age), after checking it is still this run's.

        Raises
        ------
        IonShepherdError
            If the lock was removed or taken over while this run wrote (another run may be writing).
        """
        if not self.owned():
            got = self.read()
            who = "removed" if got is None else f"taken over ({self.describe(got[0])})"
            self.token = None
            raise IonShepherdError(f"{self.path}: the store's lock was {who} while this sweep wrote; stopped "
                                   "(the batches written are kept: run again with --resume once no other run writes)")
        with contextlib.suppress(OSError):
            os.utime(self.path)

    def release(self) -> None:
        """Remove the lock file if it is still this run's (never another run's lock)."""
        if self.token is None:
            return
        try:
            if self.owned():
                self.path.unlink()
        except OSError:
            pass
        finally:
            self.token = None

    def __enter__(self) -> "StoreLock":
        return self

    def __exit__(self, *exc) -> None:
        self.release()
