"""The output layer: every file rideq writes goes through :class:`OutputSet`.

A command declares all its outputs up front (:meth:`OutputSet.add`); entering
the set checks them against each other and against the command's input files,
refuses folders, device nodes, FIFOs, dangling symbolic links and (without
``force``) existing files, and *reserves* each one with a lock file created
with ``O_CREAT | O_EXCL`` (``.NAME.rideq-lock``), so a second run writing the
same file at the same time is refused instead of silently losing one result.
Writers fill temporaries in the target folder (``.NAME.PID.tmp``); only when
every output has succeeded are they renamed onto their names (:meth:`commit`).
On any other exit — an error, Ctrl-C, SIGTERM or SIGHUP — the temporaries and
locks are removed.  A run killed with SIGKILL cannot clean up; its temporaries
and lock carry its process id and are removed by the next run once that
process no longer exists.

:func:`atomic_write` and :func:`write_text_atomic` write into the active set
when one is open (the CLI opens one per command), else through a one-file set
of their own, so library code needs no knowledge of the CLI.
"""

from __future__ import annotations

import errno
import hashlib
import os
import signal
import stat
import threading
from collections.abc import Callable, Iterable
from pathlib import Path

from .errors import InputError

__all__ = [
    "OutputSet",
    "Terminated",
    "atomic_write",
    "write_text_atomic",
    "fresh_name",
    "commit_outputs",
    "active_outputs",
    "os_error_message",
    "USER_ERRNOS",
    "input_path",
    "reset_inputs",
]

#: errno values that describe the user's environment (permissions, a full or
#: read-only disk, a bad path), not a fault of rideq: the CLI exits 2 on them
USER_ERRNOS = frozenset(
    getattr(errno, n)
    for n in (
        "EACCES", "EPERM", "EROFS", "ENOSPC", "EDQUOT", "ENAMETOOLONG", "EISDIR", "ENOTDIR",
        "ENOENT", "EEXIST", "ELOOP", "EFBIG", "EIO", "ENXIO", "ETXTBSY", "EBUSY", "EMFILE",
        "ENFILE", "EXDEV", "ENODEV", "EOVERFLOW",
    )
    if hasattr(errno, n)
)  # fmt: skip

_LOCK_TAG = "rideq-lock"
_TMP_SUFFIX = ".tmp"
_ACTIVE: OutputSet | None = None
_READ: list[tuple[str, Path]] = []  # (what, path) of every file the running command read
_RECORDING = False  # inside a command (the CLI); library calls record nothing


def input_path(path, what: str) -> Path:
    """Check a file rideq is about to read and record it as an input of the command.

    Every reader calls this before opening a user file — the files named on the command
    line and those named inside them (a sidecar's vehicle file, a track's table, a
    sweep's stored inputs) alike.  Refuses (InputError) anything that is not a regular
    file (a FIFO would block, ``/dev/zero`` never ends) and a file that the running
    command also writes: no output replaces an input, ``--force`` or not.  A missing
    file is left to the reader's own message.
    """
    p = Path(os.fspath(path))
    try:
        st = os.stat(p)
    except OSError:
        return p
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"{p}: is a folder, not a {what}")
    if not stat.S_ISREG(st.st_mode):
        raise InputError(
            f"{p}: is a device, FIFO or socket, not a regular file; rideq reads a {what} "
            "only from a regular file"
        )
    if _RECORDING:
        _READ.append((what, p))
        if _ACTIVE is not None:
            _ACTIVE.refuse_input(what, p)
    return p


def reset_inputs(recording: bool = True) -> None:
    """A command starts: forget the inputs recorded so far and record from now on
    (``recording=False``: stop recording, as for library use)."""
    global _RECORDING
    _READ.clear()
    _RECORDING = bool(recording)


class Terminated(BaseException):
    """Raised in the main thread by SIGTERM / SIGHUP while outputs are open."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum

    @property
    def exit_code(self) -> int:
        """Shell convention 128 + signal number."""
        return 128 + self.signum


def os_error_message(exc: OSError) -> str:
    """One line naming the path and the cause, e.g. ``"x.nc: cannot write: No space …"``."""
    code = errno.errorcode.get(exc.errno or 0, "")
    cause = exc.strerror or (os.strerror(exc.errno) if exc.errno else str(exc))
    where = exc.filename if exc.filename is not None else ""
    if exc.filename2 is not None:
        where = f"{where} -> {exc.filename2}"
    text = f"{where}: {cause}" if where else cause
    return f"{text} [{code}]" if code else text


def _name_max(folder: Path) -> int:
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    return True


class _Output:
    def __init__(self, option: str, path: Path) -> None:
        self.option = option
        self.path = path
        self.folder = path.parent if str(path.parent) else Path(".")
        self.lock: Path | None = None
        self.tmp: Path | None = None
        self.written = False
        self.fresh = False

    def helper_name(self, tag: str, suffix: str) -> Path:
        """``.NAME.TAG.SUFFIX`` in the target folder; a NAME too long for NAME_MAX is cut
        and ends in a digest of the whole name, so two long names never share a lock."""
        room = _name_max(self.folder) - len(tag) - len(suffix) - 2
        name = self.path.name
        if len(os.fsencode(name)) > room:
            digest = hashlib.sha256(os.fsencode(name)).hexdigest()[:16]
            head = os.fsencode(name)[: max(room - 17, 1)].decode("utf-8", "ignore")
            name = f"{head}~{digest}"
        return self.folder / f".{name}.{tag}{suffix}"


class OutputSet:
    """All output files of one command: checked, reserved, written, renamed together.

    Parameters
    ----------
    force : replace existing files (``--force``)
    inputs : ``(option, path)`` of the command's input files, which no output may name
    """

    def __init__(self, force: bool = False, inputs: Iterable[tuple[str, object]] = ()) -> None:
        self.force = bool(force)
        self.inputs: list[tuple[str, Path]] = []
        self._outputs: list[_Output] = []
        self._folders: list[tuple[str, Path]] = []
        self._new_folders: list[Path] = []
        self._entered = False
        self._committed = False
        self._old_handlers: dict[int, object] = {}
        self._previous: OutputSet | None = None
        for option, value in inputs:
            self.add_input(option, value)

    # -- declaring -------------------------------------------------------------
    def add_input(self, option: str, value) -> None:
        """Declare an input file (nothing happens if it does not exist)."""
        if value is None or value == "":
            return
        p = Path(os.fspath(value))
        if p.exists():
            self.inputs.append((option, p))

    def add(self, option: str, value, *, fresh: bool = False) -> Path | None:
        """Declare an output file for ``option`` (e.g. ``"--out"``); None/'' declares nothing.

        ``fresh``: a default name, ``stem-N.suffix`` (N = 1, 2, …) is taken instead when
        the file exists or another run holds it; see :meth:`path_of` after entering.
        """
        if self._entered:
            raise RuntimeError("outputs must be declared before the set is entered")
        if value is None or value == "":
            return None
        path = Path(os.fspath(value))
        o = _Output(option, path)
        o.fresh = fresh
        self._outputs.append(o)
        return path

    def path_of(self, option: str) -> Path | None:
        """The path reserved for ``option`` (a fresh default name may have moved on)."""
        return next((o.path for o in self._outputs if o.option == option), None)

    def add_folder(self, option: str, value) -> Path | None:
        """Declare a folder whose files (e.g. ``--figures DIR``) are outputs too.

        Files written into it are declared, checked and reserved when they are
        first written, and renamed with the others at :meth:`commit`.
        """
        if value is None or value == "":
            return None
        folder = Path(os.fspath(value))
        if folder.exists() and not folder.is_dir():
            raise InputError(f"{option} {folder}: exists and is not a folder")
        self._folders.append((option, folder))
        if not folder.exists():
            self._new_folders.append(folder)  # removed again if the run leaves it empty
        return folder

    def covers(self, path) -> bool:
        """True if ``path`` is a declared output or lies in a declared output folder."""
        if path in self:
            return True
        parent = os.path.realpath(Path(os.fspath(path)).parent)
        return any(os.path.realpath(f) == parent for _, f in self._folders)

    def _declare_late(self, path) -> _Output:
        option = next(
            opt
            for opt, f in self._folders
            if os.path.realpath(f) == os.path.realpath(Path(os.fspath(path)).parent)
        )
        o = _Output(option, Path(os.fspath(path)))
        self._check_one(o)
        self._refuse_inputs(o)
        for other in self._outputs:
            if _key(other.path) == _key(o.path):
                raise InputError(f"{option} {o.path} and {other.option} name the same file")
        self._outputs.append(o)
        try:
            self._reserve(o)
        except BaseException:
            self._outputs.remove(o)
            raise
        return o

    @property
    def declared(self) -> list[Path]:
        """The declared output paths."""
        return [o.path for o in self._outputs]

    @property
    def committed(self) -> bool:
        """True once the outputs have been renamed onto their names."""
        return self._committed

    def __contains__(self, path) -> bool:
        return self._find(path) is not None

    def _find(self, path) -> _Output | None:
        key = _key(Path(os.fspath(path)))
        for o in self._outputs:
            if _key(o.path) == key:
                return o
        return None

    # -- checks ------------------------------------------------------------------
    def check(self) -> None:
        """Refuse bad, colliding or (without ``force``) existing outputs; raise InputError."""
        seen: dict[str, _Output] = {}
        for o in self._outputs:
            self._check_one(o)
            k = _key(o.path)
            if k in seen:
                raise InputError(
                    f"{seen[k].option} {seen[k].path} and {o.option} {o.path} name the same "
                    "file: give each output its own name"
                )
            seen[k] = o
            self._refuse_inputs(o)
        self._refuse_helper_names()

    def _refuse_inputs(self, o: _Output) -> None:
        for option, p in self.inputs:
            if _same_file(o.path, p):
                raise InputError(
                    f"{o.option} {o.path} is the input file of {option} ({p}): "
                    "choose another output name"
                )
        for what, p in _READ:
            if _same_file(o.path, p):
                raise InputError(
                    f"{o.option} {o.path} is read by this command (the {what}): an input is "
                    "never replaced, --force or not; choose another output name"
                )

    def refuse_input(self, what: str, p: Path) -> None:
        """InputError if the file ``p`` that is about to be read is one of the outputs."""
        for o in self._outputs:
            if _same_file(o.path, p):
                raise InputError(
                    f"{p}: is read by this command (the {what}) and is also its output "
                    f"{o.option}: an input is never replaced, --force or not; choose "
                    "another output name"
                )

    def _refuse_helper_names(self) -> None:
        """An output may not take the name of another output's lock or temporary."""
        for o in self._outputs:
            for other in self._outputs:
                if other is o:
                    continue
                prefix = other.helper_name("", "").name  # ".NAME."
                if o.path.name.startswith(prefix) and (
                    o.path.name.endswith(_LOCK_TAG) or o.path.name.endswith(_TMP_SUFFIX)
                ):
                    raise InputError(
                        f"{o.option} {o.path}: is the name of the lock or temporary file of "
                        f"{other.option} {other.path}; choose another output name"
                    )

    def _check_one(self, o: _Output) -> None:
        p, opt = o.path, o.option
        if p.name in ("", ".", ".."):
            raise InputError(f"{opt} {p}: not a file name")
        if o.folder.is_dir() and len(os.fsencode(p.name)) > _name_max(o.folder):
            raise InputError(
                f"{opt} {p}: file name too long ({len(os.fsencode(p.name))} bytes, at most "
                f"{_name_max(o.folder)}) [ENAMETOOLONG]"
            )
        if not o.folder.exists():
            raise InputError(f"{opt} {p}: output folder does not exist: {o.folder}")
        if not o.folder.is_dir():
            raise InputError(f"{opt} {p}: {o.folder} is not a folder [ENOTDIR]")
        if o.fresh:  # a default name: any existing entry is skipped when reserving
            return
        try:
            st = os.lstat(p)
        except FileNotFoundError:
            return
        except OSError as exc:
            raise InputError(f"{opt} {p}: {os_error_message(exc)}") from None
        if stat.S_ISLNK(st.st_mode):
            try:
                target = os.stat(p)
            except OSError:
                raise InputError(
                    f"{opt} {p}: is a dangling symbolic link (to {os.readlink(p)}); "
                    "remove it or choose another name"
                ) from None
            st = target
        if stat.S_ISDIR(st.st_mode):
            raise InputError(f"{opt} {p}: is a folder, not an output file name [EISDIR]")
        if not stat.S_ISREG(st.st_mode):
            raise InputError(
                f"{opt} {p}: is a device, FIFO or socket, not a regular file; rideq writes "
                "only regular files"
            )
        if not self.force and not o.fresh:  # a fresh default name moves on instead
            raise InputError(f"{opt} {p}: the file exists; use --force to replace it")

    # -- reserving -----------------------------------------------------------------
    def __enter__(self) -> OutputSet:
        global _ACTIVE
        self.check()
        self._entered = True
        try:
            for o in self._outputs:
                if o.fresh:
                    self._reserve_fresh(o)
                    continue
                self._reserve(o)
                if not self.force and os.path.lexists(o.path):  # appeared meanwhile
                    raise InputError(
                        f"{o.option} {o.path}: the file exists; use --force to replace it"
                    )
        except BaseException:
            self._cleanup()
            raise
        self._install_signals()
        self._previous, _ACTIVE = _ACTIVE, self
        return self

    def _reserve_fresh(self, o: _Output, tries: int = 1000) -> None:
        """Reserve the first free ``stem[-N].suffix`` (a default output name)."""
        stem, suffix = o.path.stem, o.path.suffix
        for n in range(tries):
            o.path = o.path.with_name(f"{stem}-{n}{suffix}" if n else f"{stem}{suffix}")
            if os.path.lexists(o.path):
                continue
            try:
                self._reserve(o)
            except InputError:
                if o.helper_name(_LOCK_TAG, "").exists():  # another run holds this name
                    continue
                raise
            if not os.path.lexists(o.path):
                return
            self._release_one(o)
        raise InputError(f"{o.option}: no free name {stem}-N{suffix} in {o.folder}")

    def _release_one(self, o: _Output) -> None:
        if o.lock is not None:
            _unlink(o.lock)
            o.lock = None

    def _reserve(self, o: _Output) -> None:
        lock = o.helper_name(_LOCK_TAG, "")
        for attempt in range(2):
            try:
                fd = os.open(lock, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                if attempt == 0 and _stale(lock):
                    _unlink(lock)
                    continue
                raise InputError(
                    f"{o.option} {o.path}: another rideq run is writing this file (lock "
                    f"{lock.name}); wait for it, or remove the lock if no run is active"
                ) from None
            except OSError as exc:
                raise InputError(
                    f"{o.option} {o.path}: cannot write in {o.folder}: "
                    f"{os_error_message(_named(exc, o.path))}"
                ) from None
            try:
                os.write(fd, f"{os.getpid()}\n".encode())
            finally:
                os.close(fd)
            o.lock = lock
            break
        _remove_stale_temporaries(o)

    # -- writing ---------------------------------------------------------------
    def write(self, path, write: Callable[[str], object]) -> Path:
        """Call ``write(tmp)`` for the declared output ``path``; renamed at :meth:`commit`."""
        o = self._find(path)
        if o is None and self._entered and self.covers(path):
            o = self._declare_late(path)
        if o is None or not self._entered:
            raise RuntimeError(f"{path} is not a reserved output of this command")
        if self._committed:
            raise RuntimeError(f"{path}: outputs already committed")
        if o.tmp is None:
            o.tmp = o.helper_name(str(os.getpid()), _TMP_SUFFIX)
            try:
                os.close(os.open(o.tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            except FileExistsError:
                os.unlink(o.tmp)
                os.close(os.open(o.tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            except OSError as exc:
                o.tmp = None
                raise _named(exc, o.path) from None
        try:
            write(str(o.tmp))
        except OSError as exc:
            raise _named(exc, o.path) from None
        except Exception as exc:
            full = _disk_full(o.folder, o.path) or _size_limit_reached(o.tmp, o.path)
            if full is not None:  # e.g. HDF5 reports ENOSPC or EFBIG as a RuntimeError
                raise full from exc
            raise
        o.written = True
        return o.path

    def commit(self) -> list[Path]:
        """Rename every written temporary onto its name; returns the paths written."""
        if self._committed:
            return [o.path for o in self._outputs if o.written]
        todo = [o for o in self._outputs if o.written and o.tmp is not None]
        if not self.force:
            for o in todo:  # a file that appeared during the run is not ours to replace
                if os.path.lexists(o.path):
                    raise InputError(_appeared(o))
        done: list[_Output] = []
        for o in todo:
            try:
                if self.force:
                    os.replace(o.tmp, o.path)
                else:
                    _rename_no_replace(o.tmp, o.path)
            except FileExistsError:
                self._undo(done)
                raise InputError(_appeared(o)) from None
            except OSError as exc:
                self._undo(done)
                raise _named(exc, o.path) from None
            done.append(o)
        for o in done:
            o.tmp = None
        done = [o.path for o in done]
        self._committed = True
        self._release_locks()
        return done

    def _undo(self, done: list[_Output]) -> None:
        """Take back the outputs already placed: all files or none (without ``force``
        they were new files, created by this run)."""
        if not self.force:
            for o in done:
                _unlink(o.path)

    def __exit__(self, exc_type, exc, tb) -> None:
        global _ACTIVE
        _ACTIVE = self._previous
        try:
            if exc_type is None:
                self.commit()
        finally:
            self._cleanup()
            self._restore_signals()

    def _cleanup(self) -> None:
        for o in self._outputs:
            if o.tmp is not None:
                _unlink(o.tmp)
                o.tmp = None
        self._release_locks()
        for folder in self._new_folders:  # a folder this run made and left empty
            try:
                folder.rmdir()
            except OSError:
                pass

    def _release_locks(self) -> None:
        for o in self._outputs:
            self._release_one(o)

    # -- signals -------------------------------------------------------------------
    def _install_signals(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return
        for name in ("SIGTERM", "SIGHUP"):
            sig = getattr(signal, name, None)
            if sig is None:
                continue
            try:
                self._old_handlers[sig] = signal.signal(sig, _raise_terminated)
            except (ValueError, OSError):
                pass

    def _restore_signals(self) -> None:
        for sig, old in self._old_handlers.items():
            try:
                signal.signal(sig, old)
            except (ValueError, OSError, TypeError):
                pass
        self._old_handlers.clear()


def _raise_terminated(signum, frame) -> None:
    raise Terminated(signum)


def _appeared(o: _Output) -> str:
    return (
        f"{o.option} {o.path}: a file of that name was created while rideq ran; it is "
        "kept and nothing was written: run again with another name or --force"
    )


def _rename_no_replace(src: Path, dst: Path) -> None:
    """Move ``src`` onto ``dst`` only if ``dst`` does not exist (FileExistsError else).

    A hard link is created atomically or not at all; file systems without hard
    links fall back to a checked rename (a race of microseconds remains there).
    """
    try:
        os.link(src, dst)
    except FileExistsError:
        raise
    except OSError as exc:
        if exc.errno not in (errno.EPERM, errno.EOPNOTSUPP, errno.EXDEV, errno.EMLINK):
            raise
        if os.path.lexists(dst):
            raise FileExistsError(errno.EEXIST, os.strerror(errno.EEXIST), str(dst)) from None
        os.rename(src, dst)
        return
    _unlink(src)


def _key(p: Path) -> str:
    return os.path.normcase(os.path.abspath(os.path.join(os.path.realpath(p.parent), p.name)))


def _same_file(a: Path, b: Path) -> bool:
    if _key(a) == _key(b) or os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _named(exc: OSError, path) -> OSError:
    """The same error, naming the user's path instead of a temporary."""
    out = OSError(exc.errno, exc.strerror or str(exc), str(path))
    return out


def _unlink(p: Path) -> None:
    try:
        os.unlink(p)
    except OSError:
        pass


def _stale(lock: Path) -> bool:
    """A lock whose process no longer runs (a run killed with SIGKILL)."""
    try:
        pid = int(lock.read_text().strip() or "0")
    except (OSError, ValueError):
        return False
    return not _pid_alive(pid)


def _remove_stale_temporaries(o: _Output) -> None:
    prefix = o.helper_name("", "").name  # ".NAME."
    try:
        names = os.listdir(o.folder)
    except OSError:
        return
    for n in names:
        if n.startswith(prefix) and n.endswith(_TMP_SUFFIX):
            tag = n[len(prefix) : -len(_TMP_SUFFIX)]
            if tag.isdigit() and int(tag) != os.getpid() and not _pid_alive(int(tag)):
                _unlink(o.folder / n)


def _disk_full(folder: Path, path: Path) -> OSError | None:
    """An ENOSPC error naming ``path`` if ``folder``'s file system has no free block."""
    try:
        st = os.statvfs(folder)
    except (OSError, AttributeError):
        return None
    if st.f_bavail == 0:
        return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
    return None


def _size_limit_reached(tmp: Path | None, path: Path) -> OSError | None:
    """An EFBIG error naming ``path`` if the temporary has reached the process's file size
    limit (``ulimit -f``), which libraries such as HDF5 report in their own words."""
    try:
        import resource

        soft, _hard = resource.getrlimit(resource.RLIMIT_FSIZE)
        if soft == resource.RLIM_INFINITY or tmp is None:
            return None
        size = os.path.getsize(tmp)
    except (ImportError, OSError, ValueError):
        return None
    if size >= soft - (1 << 20):
        return OSError(
            errno.EFBIG, f"file size limit reached ({soft} bytes, ulimit -f)", str(path)
        )
    return None


def active_outputs() -> OutputSet | None:
    """The output set of the running command, if any."""
    return _ACTIVE


def commit_outputs() -> list[Path]:
    """Commit the active output set now (before printing results); [] if none."""
    return _ACTIVE.commit() if _ACTIVE is not None else []


def atomic_write(path: str | Path, write: Callable[[str], object]) -> Path:
    """Call ``write(tmp_path)`` and put the result at ``path``; no partial file on error.

    Inside a command the file must be one of its declared outputs and appears
    when the command commits; outside one, a one-file :class:`OutputSet` (that
    replaces an existing regular file) is used.
    """
    active = _ACTIVE
    if active is not None and active.covers(path):
        return active.write(path, write)
    one = OutputSet(force=True)
    one.add("output", path)
    with one:
        one.write(path, write)
    return Path(path)


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path`` atomically."""

    def write(tmp):
        with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)

    return atomic_write(path, write)


def fresh_name(path: str | Path) -> Path:
    """``path`` if it does not exist, else the first free ``stem-N.suffix`` (N = 1, 2, …)."""
    p = Path(path)
    n = 0
    cand = p
    while os.path.lexists(cand) or os.path.lexists(_Output("", cand).helper_name(_LOCK_TAG, "")):
        n += 1
        cand = p.with_name(f"{p.stem}-{n}{p.suffix}")
    return cand
