"""rosbag2 recording and reading for Bob, without ROS at import time.

This module wraps ``rosbags`` (pure Python, pinned at 0.11.9) so that

* a recorder node can write the CDR bytes that rclpy hands over with
  ``raw=True`` into a real rosbag2 bag (metadata version 9, the format that
  rosbag2 on Jazzy and Kilted writes and reads), and
* evaluation code can read any such bag back as Python message objects.

Nothing here imports rclpy; ``ament_index_python`` is imported lazily and is
optional.

Bag layout and format
---------------------
``BagRecorder(path)`` creates the folder ``path`` holding ``<name>.db3`` (or
``<name>.mcap``) and, on ``close()``, ``metadata.yaml``.  Every topic carries
``offered_qos_profiles`` in the version-9 form (a YAML list of maps with
lower-case policy names)::

    offered_qos_profiles:
    - history: keep_last
      depth: 1
      reliability: reliable
      durability: transient_local
      deadline: {sec: 9223372036, nsec: 854775807}
      lifespan: {sec: 9223372036, nsec: 854775807}
      liveliness: automatic
      liveliness_lease_duration: {sec: 9223372036, nsec: 854775807}
      avoid_ros_namespace_conventions: false

The same profiles are stored per topic in the storage file (sqlite3 ``topics``
table / mcap channel metadata), together with the full message definitions
(sqlite3 ``message_definitions`` table / mcap schemas) and RIHS01 type hashes.
``ros2 bag play`` re-offers the recorded profile, so latched topics
(``qos="latched"``: transient_local, depth 1, e.g. ``/robot_description``)
re-latch for late subscribers.

Crash safety and the default storage
------------------------------------
rosbags writes ``metadata.yaml`` only in ``close()``; a killed process never
leaves one.  What remains of the data differs by storage:

* sqlite3 (default): rosbags itself would keep every message in one open
  transaction until ``close()``, so a kill would lose *all* of them.  The
  recorder therefore commits after ``add_topic``, after a message on a
  transient_local topic (at once, but at most one such commit every
  ``latched_commit_s``, 0.1 s: a flood of
  selections, 70 a second in the soak, otherwise costs a disk commit each and
  slowed the lock-step loop to the disk's pace; one that comes sooner is committed
  with the next write after that), and otherwise every ``commit_every`` messages,
  ``commit_interval_s`` seconds or 1 MiB, whichever comes first (``flush()``
  commits on demand).  After a kill the ``.db3`` holds every committed message;
  the uncommitted tail is lost.  A ``<name>.db3-journal`` may remain: if SQLite
  had already spilled uncommitted pages into the ``.db3`` it is "hot" and the
  readers here first let SQLite roll it back (its normal recovery, which edits
  the file in place).  ``read_bag`` and ``bag_summary`` read such an unclosed
  bag directly (``BagSummary.closed`` is False), and ``recover_bag``
  writes the missing ``metadata.yaml`` so that ``ros2 bag info/play`` accept
  it (on a ROS machine ``ros2 bag reindex <bag> -s sqlite3`` does the same).
* mcap: rosbags buffers up to 1 MiB per chunk in memory and writes the
  summary and footer only on close.  After a kill the file is empty or ends
  without a footer; rosbags cannot read it at all (``mcap recover`` from the
  mcap CLI may salvage complete chunks).  Use mcap only for bags that are
  closed normally.

Hence sqlite3 is the default.  A Python exception (including
KeyboardInterrupt) inside ``with BagRecorder(...)`` still closes the bag
properly: the messages written so far are valid data.

Do not read a bag while it is still being written.
"""

from __future__ import annotations

import functools
import operator
import sqlite3
import struct
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rosbags.interfaces import (
    ConnectionExtRosbag2,
    MessageDefinitionFormat,
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import Reader, ReaderError, StoragePlugin, Writer, WriterError
from rosbags.rosbag2.metadata import dump_qos_v9
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Writer
from rosbags.typesys import Stores, TypesysError, get_types_from_idl, get_types_from_msg, get_typestore

if TYPE_CHECKING:
    from collections.abc import Iterable, Iterator, Sequence

    from rosbags.interfaces import Connection
    from rosbags.typesys.store import Typestore

__all__ = [
    "BAG_VERSION",
    "DEFAULT_STORAGE",
    "QOS_PRESETS",
    "STORAGES",
    "BagError",
    "BagExistsError",
    "BagNotFoundError",
    "BagRecorder",
    "BagSummary",
    "bag_summary",
    "make_typestore",
    "qos_from_rclpy",
    "read_bag",
    "recover_bag",
]

#: rosbag2 metadata version written (the one rosbag2 on Jazzy and Kilted writes).
BAG_VERSION = 9
#: Storage used when none is given; survives a killed process (see module doc).
DEFAULT_STORAGE = "sqlite3"
_STORAGES = {"sqlite3": StoragePlugin.SQLITE3, "mcap": StoragePlugin.MCAP}
#: The storages ``BagRecorder`` writes and every reader here reads.
STORAGES = tuple(_STORAGES)
_TYPESTORE = Stores.ROS2_KILTED
_MAX_PENDING_BYTES = 1 << 20

#: RMW_DURATION_INFINITE as rmw reports it (what real recordings carry).
_INFINITE = QosTime(9223372036, 854775807)


def _qos(depth: int, reliability: QosReliability, durability: QosDurability) -> Qos:
    return Qos(
        QosHistory.KEEP_LAST, depth, reliability, durability,
        _INFINITE, _INFINITE, QosLiveliness.AUTOMATIC, _INFINITE, False,
    )


#: Offered QoS presets for ``BagRecorder.add_topic``.
QOS_PRESETS: dict[str, Qos] = {
    # rclpy's default publisher profile (keep_last 10, reliable, volatile)
    "default": _qos(10, QosReliability.RELIABLE, QosDurability.VOLATILE),
    # a latched topic (/robot_description, /task_goal, /skill_select)
    "latched": _qos(1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL),
    # rclpy's qos_profile_sensor_data (keep_last 5, best_effort, volatile)
    "sensor": _qos(5, QosReliability.BEST_EFFORT, QosDurability.VOLATILE),
}

_TFMESSAGE = "geometry_msgs/TransformStamped[] transforms\n"


class BagError(Exception):
    """A bag cannot be written or read (missing, corrupt, misuse)."""


class BagExistsError(BagError, FileExistsError):
    """The output folder exists already; bags are never overwritten."""


class BagNotFoundError(BagError, FileNotFoundError):
    """No bag at the given path."""


# --------------------------------------------------------------------------- types


def _bob_interfaces_msg_dir() -> Path:
    """Find bob_interfaces' ``msg`` folder: ament index first, else the source tree."""
    try:
        from ament_index_python.packages import get_package_share_directory

        share = Path(get_package_share_directory("bob_interfaces")) / "msg"
        if share.is_dir():
            return share
    except (ImportError, LookupError, OSError, ValueError):
        pass
    src = Path(__file__).resolve().parents[3] / "bob_interfaces" / "msg"
    if src.is_dir():
        return src
    raise BagError(
        "cannot find bob_interfaces message definitions: not in the ament index "
        f"(source tools/env.sh or install/setup.bash) and not at {src}"
    )


@functools.cache
def make_typestore() -> Typestore:
    """Return the shared rosbags typestore: ROS 2 Kilted plus bob_interfaces.

    The store holds every standard Kilted message (std, geometry, sensor,
    visualization, rosgraph, tf2 ...), each ``bob_interfaces/msg/*.msg``
    parsed from its text, and ``tf2_msgs/msg/TFMessage`` (added if the store
    lacked it).  It is built once and cached; treat it as read-only
    (``read_bag`` only ever adds types it finds embedded in a bag).

    Note that rosbags drops ``.msg`` default values (``int32 index -1``):
    its message classes need every field given explicitly.
    """
    return _build_typestore({})


def _build_typestore(own: dict[str, Any]) -> Typestore:
    """Kilted, tf2_msgs, and bob_interfaces as installed, except the types in `own`
    (definitions parsed from a bag), which are used instead."""
    store = get_typestore(_TYPESTORE)
    typs: dict[str, Any] = {}
    for path in sorted(_bob_interfaces_msg_dir().glob("*.msg")):
        name = f"bob_interfaces/msg/{path.stem}"
        if name not in own:
            typs.update(get_types_from_msg(path.read_text(), name))
    if "tf2_msgs/msg/TFMessage" not in store.fielddefs:
        typs.update(get_types_from_msg(_TFMESSAGE, "tf2_msgs/msg/TFMessage"))
    typs.update(own)
    store.register(typs)
    return store


def _store_for(connections: list[Connection]) -> Typestore:
    """The store to read a bag with. The shared one, unless the bag embeds a
    bob_interfaces message as it was when recorded and that differs from the installed
    one (a field added since, e.g. JointCommand.after_reference): then a store of the
    bag's own definitions, so a bag recorded by an earlier version still reads (CDR has
    no field names: read with the new definition, it would fail or read garbage)."""
    store = make_typestore()
    own: dict[str, Any] = {}
    for conn in connections:
        if (conn.msgtype.startswith("bob_interfaces/") and conn.msgtype in store.fielddefs
                and conn.msgdef.format == MessageDefinitionFormat.MSG and conn.msgdef.data):
            try:
                embedded = get_types_from_msg(conn.msgdef.data, conn.msgtype)
            except (TypesysError, IndexError, ValueError) as exc:
                raise BagError(f"bad definition of {conn.msgtype} embedded in the bag: {exc}") from exc
            # The type and any bob_interfaces type it holds, as recorded.
            own.update({name: fields for name, fields in embedded.items() if name.startswith("bob_interfaces/")
                        and name in store.fielddefs and fields != store.fielddefs[name]})
    if own:
        store = _build_typestore(own)
    _ensure_types(store, connections)
    return store


def qos_from_rclpy(profile: Any) -> Qos:
    """Convert an rclpy ``QoSProfile`` (duck-typed; rclpy is not imported) to a rosbags ``Qos``.

    Use it with ``node.get_publishers_info_by_topic(topic)[i].qos_profile`` to
    record exactly what the publishers offer.  rclpy's and rosbags' policy enums
    share rmw's numbering.
    """

    def duration(d: Any) -> QosTime:
        sec, nsec = divmod(int(d.nanoseconds), 1_000_000_000)
        return QosTime(sec, nsec)

    return Qos(
        QosHistory(int(profile.history)),
        int(profile.depth),
        QosReliability(int(profile.reliability)),
        QosDurability(int(profile.durability)),
        duration(profile.deadline),
        duration(profile.lifespan),
        QosLiveliness(int(profile.liveliness)),
        duration(profile.liveliness_lease_duration),
        bool(profile.avoid_ros_namespace_conventions),
    )


def _profiles(qos: str | Qos | Sequence[Qos]) -> list[Qos]:
    if isinstance(qos, str):
        try:
            return [QOS_PRESETS[qos]]
        except KeyError:
            raise BagError(f"unknown QoS preset {qos!r}; use one of {sorted(QOS_PRESETS)}") from None
    if isinstance(qos, Qos):
        return [qos]
    profiles = list(qos)
    if not profiles or not all(isinstance(p, Qos) for p in profiles):
        raise BagError(f"qos must be a preset name, a rosbags Qos or a list of Qos, not {qos!r}")
    return profiles


# ------------------------------------------------------------------------- writing


class BagRecorder:
    """Write a rosbag2 bag from CDR bytes (``write_raw``) or rosbags messages (``write``).

    ``storage`` is ``"sqlite3"`` (default: survives a killed process, see the
    module doc) or ``"mcap"`` (readable only after ``close()``).  The folder
    ``path`` must not exist; it is created at once.  Usable as a context
    manager, which closes the bag even when the body raises.  All methods are
    thread-safe (rclpy executors may call from any thread).

    Example::

        with BagRecorder(run_dir / "bag") as bag:
            bag.add_topic("/robot_description", "std_msgs/msg/String", qos="latched")
            bag.add_topic("/bob/state", "bob_interfaces/msg/BobState")
            bag.write_raw("/bob/state", stamp_ns, cdr_bytes)  # from a raw=True subscription
    """

    def __init__(
        self,
        path: str | Path,
        storage: str = DEFAULT_STORAGE,
        *,
        commit_interval_s: float = 1.0,
        commit_every: int = 100,
        latched_commit_s: float = 0.1,
        typestore: Typestore | None = None,
    ) -> None:
        """Create the bag folder and open the storage.

        Args:
            path: Bag folder to create.
            storage: ``"sqlite3"`` or ``"mcap"``.
            commit_interval_s: sqlite3: commit at least this often while messages arrive.
            commit_every: sqlite3: commit at least every this many messages.
            latched_commit_s: sqlite3: a latched topic's message is committed at once,
                unless one was less than this long ago: then with the next write after that.
            typestore: Types for message definitions and ``write``; default ``make_typestore()``.

        Raises:
            BagExistsError: ``path`` exists already (nothing is touched).
            BagError: Unknown storage.
        """
        if storage not in _STORAGES:
            raise BagError(f"unknown storage {storage!r}; use one of {sorted(_STORAGES)}")
        self.path = Path(path)
        self.storage = storage
        self._typestore = typestore or make_typestore()
        self._commit_interval_s = float(commit_interval_s)
        self._commit_every = max(1, int(commit_every))
        self._latched_commit_s = float(latched_commit_s)
        self._latched_pending = False
        self._last_latched_commit = float("-inf")
        self._lock = threading.RLock()
        self._connections: dict[str, Connection] = {}
        self._latched: set[str] = set()
        self._counts: dict[str, int] = {}
        self._pending = 0
        self._pending_bytes = 0
        self._latched_pending = False
        self._last_commit = time.monotonic()
        exists = f"{self.path} exists already; refusing to overwrite a previous bag"
        if self.path.exists():
            raise BagExistsError(exists)
        try:
            self._writer: Writer | None = Writer(
                self.path, version=BAG_VERSION, storage_plugin=_STORAGES[storage]
            )
            self._writer.open()
        except WriterError as exc:
            if "exists already" in str(exc):
                raise BagExistsError(exists) from None
            raise BagError(f"cannot create bag {self.path}: {exc}") from exc
        self._sqlite = isinstance(self._writer.storage, Sqlite3Writer)
        if self._sqlite:
            # rosbags opens sqlite with check_same_thread=True; its schema is already
            # committed (executescript), so reopen the connection for use from any thread.
            st = self._writer.storage
            st.conn.close()
            st.conn = sqlite3.connect(f"file:{st.path}", uri=True, check_same_thread=False)
            st.cursor = st.conn.cursor()

    # -- topics ---------------------------------------------------------------

    def add_topic(self, topic: str, msgtype: str, qos: str | Qos | Sequence[Qos] = "default") -> None:
        """Register ``topic`` with type ``msgtype`` (e.g. ``"sensor_msgs/msg/JointState"``).

        ``qos`` is a preset (``"default"``, ``"latched"``, ``"sensor"``, see
        ``QOS_PRESETS``), a rosbags ``Qos`` or a list of them (one per
        publisher); it is what ``ros2 bag play`` will offer.
        """
        profiles = _profiles(qos)
        with self._lock:
            writer = self._open_writer()
            if topic in self._connections:
                raise BagError(f"topic {topic!r} was added already")
            if msgtype not in self._typestore.fielddefs:
                raise BagError(f"unknown message type {msgtype!r} (not in the typestore)")
            try:
                conn = writer.add_connection(
                    topic, msgtype, typestore=self._typestore, offered_qos_profiles=profiles
                )
            except (WriterError, TypesysError, KeyError) as exc:
                raise BagError(f"cannot add topic {topic!r} ({msgtype}): {exc}") from exc
            self._connections[topic] = conn
            self._counts[topic] = 0
            if any(p.durability == QosDurability.TRANSIENT_LOCAL for p in profiles):
                self._latched.add(topic)
            self._commit()

    @property
    def topics(self) -> dict[str, str]:
        """Topic -> message type of the added topics."""
        return {t: c.msgtype for t, c in self._connections.items()}

    @property
    def counts(self) -> dict[str, int]:
        """Topic -> messages written so far."""
        with self._lock:
            return dict(self._counts)

    @property
    def closed(self) -> bool:
        """Whether ``close()`` has run."""
        return self._writer is None

    # -- messages -------------------------------------------------------------

    def write_raw(self, topic: str, timestamp_ns: int, data: bytes | bytearray | memoryview) -> None:
        """Write one CDR-serialized message (e.g. from an rclpy ``raw=True`` subscription).

        ``timestamp_ns`` is the bag (receive) time in nanoseconds; ``ros2 bag
        play`` paces messages by it.  The bytes are stored as given.
        """
        try:
            stamp = operator.index(timestamp_ns)
        except TypeError:
            stamp = -1
        if stamp < 0:
            raise BagError(f"timestamp_ns must be a non-negative integer, not {timestamp_ns!r}")
        with self._lock:
            writer = self._open_writer()
            try:
                conn = self._connections[topic]
            except KeyError:
                known = sorted(self._connections)
                raise BagError(f"topic {topic!r} was not added; added: {known}") from None
            writer.write(conn, stamp, bytes(data))
            self._counts[topic] += 1
            if self._sqlite:
                self._pending += 1
                self._pending_bytes += len(data)
                self._latched_pending |= topic in self._latched
                now = time.monotonic()
                since = now - self._last_commit
                # A latched message is committed at once unless another was, less than
                # latched_commit_s ago; then with the next write after that.
                latched_due = self._latched_pending and now - self._last_latched_commit >= self._latched_commit_s
                if latched_due:
                    self._last_latched_commit = now
                if (
                    latched_due
                    or self._pending >= self._commit_every
                    or self._pending_bytes >= _MAX_PENDING_BYTES
                    or since >= self._commit_interval_s
                ):
                    self._commit()

    def write(self, topic: str, timestamp_ns: int, message: object) -> None:
        """Serialize a rosbags message object of the topic's type and write it."""
        msgtype = self._connections[topic].msgtype if topic in self._connections else None
        if msgtype is None:
            raise BagError(f"topic {topic!r} was not added; added: {sorted(self._connections)}")
        if getattr(message, "__msgtype__", None) != msgtype:
            raise BagError(f"{topic!r} takes {msgtype}, got {type(message).__name__}")
        try:
            data = self._typestore.serialize_cdr(message, msgtype)
        except Exception as exc:  # rosbags raises assorted errors on bad field values
            raise BagError(f"cannot serialize message for {topic!r} as {msgtype}: {exc}") from exc
        self.write_raw(topic, timestamp_ns, data)

    def flush(self) -> None:
        """Make everything written so far survive a crash (sqlite3: commit; mcap: no-op)."""
        with self._lock:
            self._open_writer()
            self._commit()

    def close(self) -> None:
        """Commit, finalize the storage and write ``metadata.yaml``. Idempotent."""
        with self._lock:
            writer, self._writer = self._writer, None
            if writer is not None:
                writer.close()

    def __enter__(self) -> BagRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- internals ------------------------------------------------------------

    def _open_writer(self) -> Writer:
        if self._writer is None:
            raise BagError(f"bag {self.path} is closed")
        return self._writer

    def _commit(self) -> None:
        if self._sqlite and self._writer is not None and self._writer.storage is not None:
            self._writer.storage.conn.commit()
        self._pending = 0
        self._pending_bytes = 0
        self._latched_pending = False
        self._last_commit = time.monotonic()


# ------------------------------------------------------------------------- reading


@dataclass(frozen=True)
class BagSummary:
    """What ``bag_summary`` reports about a bag."""

    topics: dict[str, tuple[str, int]]
    """Topic -> (message type, message count)."""
    duration_ns: int
    """Last minus first message timestamp (0 for fewer than two messages)."""
    start_ns: int | None
    """First message timestamp, None if the bag is empty."""
    end_ns: int | None
    """Last message timestamp, None if the bag is empty."""
    message_count: int
    storage: str
    """``"sqlite3"`` or ``"mcap"``."""
    closed: bool
    """False for a bag whose recorder died before ``close()`` (no metadata.yaml)."""
    qos: dict[str, list[Qos]] = field(default_factory=dict)
    """Topic -> recorded offered QoS profiles."""


def _storage_files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.iterdir() if p.suffix in (".db3", ".mcap") and p.is_file())


def _rollback_hot_journal(db: Path) -> None:
    """Let SQLite roll back the transaction a killed writer left in ``<db>-journal``.

    rosbags reads sqlite with ``immutable=1``, which ignores a hot journal; a
    normal connection rolls it back on first read, restoring the last commit.
    """
    if not db.with_name(db.name + "-journal").exists():
        return
    try:
        con = sqlite3.connect(f"file:{db}?mode=rw", uri=True)
        try:
            con.execute("SELECT count(*) FROM sqlite_master").fetchone()
        finally:
            con.close()
    except sqlite3.Error as exc:
        raise BagError(f"cannot recover unclosed sqlite3 bag file {db}: {exc}") from exc


def _resolve(path: str | Path) -> tuple[Path, bool]:
    """Map a bag path to what rosbags' Reader opens; return (reader path, closed)."""
    p = Path(path)
    if not p.exists():
        raise BagNotFoundError(f"no bag at {p}")
    if not p.is_dir():
        if p.suffix == ".db3":
            _rollback_hot_journal(p)
        elif p.suffix == ".mcap":
            return p, _mcap_complete(p)
        return p, (p.parent / "metadata.yaml").exists()
    if (p / "metadata.yaml").exists():
        return p, True
    files = _storage_files(p)
    if not files:
        raise BagNotFoundError(f"{p} is not a rosbag2 bag: no metadata.yaml and no .db3/.mcap file")
    if len(files) > 1:
        names = [f.name for f in files]
        raise BagError(f"unclosed bag {p} (no metadata.yaml) has several storage files {names}")
    f = files[0]
    if f.suffix == ".mcap":
        if _mcap_complete(f):
            # A whole MCAP file (its summary and footer there) describes itself: a bag whose
            # metadata.yaml went missing, or one written by another tool. Read the file.
            return f, True
        raise BagError(
            f"bag {p} was not closed (no metadata.yaml) and its mcap file {f.name} lacks the "
            "summary/footer written on close; rosbags cannot read it (try `mcap recover`). "
            "Record with the default sqlite3 storage to survive crashes."
        )
    _rollback_hot_journal(f)
    return f, False


def _mcap_complete(path: Path) -> bool:
    """Whether an MCAP file was closed: it ends in a footer whose summary can be read
    (the `mcap` library's reader; a killed writer leaves neither)."""
    from mcap.exceptions import McapError
    from mcap.reader import SeekingReader

    try:
        with open(path, "rb") as f:
            return SeekingReader(f).get_summary() is not None
    except (McapError, OSError, ValueError, EOFError, struct.error):
        return False


def _open(path: str | Path) -> tuple[Reader, bool]:
    target, closed = _resolve(path)
    try:
        reader = Reader(target)
        reader.open()
    except (ReaderError, OSError, ValueError, KeyError, TypeError) as exc:
        raise BagError(f"cannot read bag {path}: {exc}") from exc
    return reader, closed


def _storage_id(reader: Reader) -> str:
    name = type(reader.storage).__name__
    if name == "DirectoryReader":
        name = type(reader.storage.storages[0]).__name__ if reader.storage.storages else ""
    return "mcap" if "Mcap" in name else "sqlite3"


def _ensure_types(store: Typestore, connections: Iterable[Connection]) -> None:
    """Register types the store lacks from the definitions embedded in the bag."""
    for conn in connections:
        if conn.msgtype in store.fielddefs:
            continue
        fmt, text = conn.msgdef.format, conn.msgdef.data
        try:
            if fmt == MessageDefinitionFormat.MSG:
                store.register(get_types_from_msg(text, conn.msgtype))
            elif fmt == MessageDefinitionFormat.IDL:
                sep = "=" * 80 + "\n"
                typs: dict[str, Any] = {}
                if text.startswith(sep):
                    chunks = [c.split("\n", 1)[1] for c in text.split(sep)[1:]]
                else:
                    chunks = [text]
                for idl in chunks:
                    typs.update(get_types_from_idl(idl))
                store.register(typs)
        except (TypesysError, IndexError, ValueError) as exc:
            raise BagError(f"bad definition of {conn.msgtype} embedded in the bag: {exc}") from exc
        if conn.msgtype not in store.fielddefs:
            raise BagError(f"type {conn.msgtype} of {conn.topic} is unknown and not embedded in the bag")


def _deserialize(store: Typestore, raw: bytes | memoryview, typename: str) -> object:
    """CDR-decode like ``Typestore.deserialize_cdr``, but accept trailing bytes.

    rosbags rejects more than 3 bytes after the message, yet rmw_fastrtps'
    ``serialize_message`` returns its *estimated* size (e.g. 8 stray bytes for a
    JointState with an empty float64[]), and rclcpp/rosbag2 ignore such tails.
    """
    if len(raw) < 4 or bytes(raw[:2]) not in (b"\x00\x00", b"\x00\x01"):
        raise BagError(f"invalid or unsupported CDR encapsulation for {typename}")
    msgdef = store.get_msgdef(typename)
    func = msgdef.deserialize_cdr_le if raw[1] else msgdef.deserialize_cdr_be
    message, _ = func(memoryview(raw)[4:], 0, msgdef.cls, store)
    return message


def read_bag(
    path: str | Path, topics: Iterable[str] | None = None
) -> Iterator[tuple[str, str, int, object]]:
    """Yield ``(topic, msgtype, timestamp_ns, message)`` in timestamp order.

    ``path`` is a bag folder (closed, or left unclosed by a killed sqlite3
    recorder) or a single ``.db3``/``.mcap`` file.  ``topics`` restricts the
    output; naming a topic the bag lacks is an error.  Messages are rosbags
    objects deserialized with ``make_typestore()`` (types the store lacks, and
    bob_interfaces types whose embedded definition differs from the installed
    one, are taken from the definitions embedded in the bag).  Unlike plain rosbags,
    trailing bytes after a complete CDR message are accepted.

    The bag is checked when ``read_bag`` is called (so a missing bag raises
    here, not at the first ``next``); it is read lazily while iterating.

    Raises:
        BagNotFoundError: Nothing at ``path``.
        BagError: Corrupt or unreadable bag, unknown topic, unusable type.
    """
    reader, _ = _open(path)
    try:
        available = {c.topic for c in reader.connections}
        wanted = set(topics) if topics is not None else available
        if missing := wanted - available:
            raise BagError(f"bag {path} has no topic(s) {sorted(missing)}; it has {sorted(available)}")
        store = _store_for([c for c in reader.connections if c.topic in wanted])
    finally:
        reader.close()
    return _iterate(path, wanted, store)


def _iterate(path: str | Path, wanted: set[str],
             store: Typestore) -> Iterator[tuple[str, str, int, object]]:
    reader, _ = _open(path)
    try:
        conns = [c for c in reader.connections if c.topic in wanted]
        if not conns:
            return
        for conn, stamp, raw in reader.messages(connections=conns):
            try:
                msg = _deserialize(store, raw, conn.msgtype)
            except Exception as exc:  # rosbags raises assorted errors on bad bytes
                where = f"a {conn.msgtype} on {conn.topic} at {stamp}"
                raise BagError(f"cannot deserialize {where}: {exc}") from exc
            yield conn.topic, conn.msgtype, stamp, msg
    except ReaderError as exc:
        raise BagError(f"cannot read bag {path}: {exc}") from exc
    finally:
        reader.close()


def bag_summary(path: str | Path) -> BagSummary:
    """Summarize a bag: topic -> (msgtype, count), duration, time range, QoS.

    Accepts the same paths as ``read_bag``, including an unclosed sqlite3 bag
    (``closed=False``; its counts are those of the committed messages).
    """
    reader, closed = _open(path)
    try:
        topics = {t: (info.msgtype or "", info.msgcount) for t, info in reader.topics.items()}
        qos = {
            c.topic: list(c.ext.offered_qos_profiles)
            for c in reader.connections
            if isinstance(c.ext, ConnectionExtRosbag2)
        }
        count = reader.message_count
        # rosbags reports end_time as last timestamp + 1 ns.
        start = reader.start_time if count else None
        end = reader.end_time - 1 if count else None
        storage = _storage_id(reader)
    finally:
        reader.close()
    duration = (end - start) if start is not None and end is not None else 0
    return BagSummary(topics, duration, start, end, count, storage, closed, qos)


def recover_bag(path: str | Path) -> bool:
    """Write ``metadata.yaml`` for a sqlite3 bag whose recorder died; False if it was closed.

    Rolls back the killed transaction (SQLite's normal recovery), then writes
    metadata for the committed messages, like ``ros2 bag reindex``; afterwards
    ``ros2 bag info/play`` accept the bag.
    """
    folder = Path(path)
    if not folder.is_dir():
        raise BagNotFoundError(f"no bag folder at {folder}")
    if (folder / "metadata.yaml").exists():
        return False
    target, _ = _resolve(folder)
    summary = bag_summary(target)
    reader, _ = _open(target)
    try:
        conns = list(reader.connections)
    finally:
        reader.close()
    start = summary.start_ns or 0
    info = {
        "version": BAG_VERSION,
        "storage_identifier": "sqlite3",
        "relative_file_paths": [target.name],
        "duration": {"nanoseconds": summary.duration_ns},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": summary.message_count,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": c.topic,
                    "type": c.msgtype,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": dump_qos_v9(list(c.ext.offered_qos_profiles)),
                    "type_description_hash": c.digest,
                },
                "message_count": c.msgcount,
            }
            for c in conns
        ],
        "compression_format": "",
        "compression_mode": "",
        "files": [
            {
                "path": target.name,
                "starting_time": {"nanoseconds_since_epoch": start},
                "duration": {"nanoseconds": summary.duration_ns},
                "message_count": summary.message_count,
            }
        ],
        "custom_data": None,
        "ros_distro": "rosbags",
    }
    from io import StringIO

    from ruamel.yaml import YAML

    yaml = YAML(typ="safe")
    yaml.default_flow_style = False
    text = StringIO()
    yaml.dump({"rosbag2_bagfile_information": info}, text)
    tmp = folder / "metadata.yaml.tmp"
    tmp.write_text(text.getvalue(), "utf8")
    tmp.replace(folder / "metadata.yaml")
    return True
