# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Bags whose recording was cut (a killed recorder, a lost machine): what they hold, rebuilt.

A rosbag2 MCAP file gets its summary, index and footer only when the writer closes it, and
``metadata.yaml`` only after that; a recorder killed with SIGKILL leaves neither, and rosbags
(as ``ros2 bag``) refuses the bag. What the file holds up to the cut is still there, record
by record: :func:`scan_mcap` reads it as a stream (schemas, channels, every message of each
complete chunk, the complete message records of the chunk the cut went through when it is
uncompressed) and says where and why it stops. :func:`reindex` rebuilds a valid bag from
that, in the spirit of ``ros2 bag reindex``: a new MCAP file with its summary and index and
a ``metadata.yaml`` whose ``custom_data`` says the recording was cut, where, and how much was
recovered; the cut file is kept beside it as ``NAME.mcap.cut``.

The recorder writes ``metadata.yaml`` early and keeps it current
(:func:`write_metadata`, ``custom_data`` :data:`RECORDING_KEY`: ``recording``) and, when it
closes the bag, writes ``closed``: so a bag says whether its recording ended cleanly
(:func:`bag_state`).

"""

from dataclasses import dataclass, field
from pathlib import Path
import shutil
import struct
import zlib

MAGIC = b'\x89MCAP0\r\n'
#: ``custom_data`` key of ``metadata.yaml``: how the recording ended.
RECORDING_KEY = 'active_suspension.recording'
#: ... its values: still being recorded (or killed while it was), closed by the recorder,
#: rebuilt by :func:`reindex` from a cut file.
RECORDING, CLOSED, CUT = 'recording', 'closed', 'cut'
#: ``custom_data`` key of a rebuilt bag: what was recovered from the cut file.
CUT_KEY = 'active_suspension.cut'
#: ``custom_data`` key written by ``suspension bringup`` once the run ended: ``ok``, or why
#: the run's result is not the scenario's (a foreign publisher, a node that died, ...).
RUN_KEY = 'active_suspension.run'

_SCHEMA, _CHANNEL, _MESSAGE, _CHUNK, _FOOTER, _DATA_END = 0x03, 0x04, 0x05, 0x06, 0x02, 0x0F


class RepairError(ValueError):
    """A bag that cannot be repaired: names the file and the problem."""


@dataclass
class McapScan:
    """
    What an MCAP file holds, read as a stream up to its end or its cut.

    Attributes
    ----------
    path : Path
        The storage file.
    size : int
        Its size [bytes].
    schemas : dict of int -> (str, str, str)
        Schema id -> name (the message type), encoding, definition.
    channels : dict of int -> (str, int, str, bytes)
        Channel id -> topic, schema id, message encoding, metadata (serialized map).
    messages : list of (int, int, bytes)
        (channel id, log time [ns], serialized data), in file order.
    complete : bool
        True when the file ends with its footer (closed by its writer).
    chunks : int
        Complete chunks read.
    partial : int
        Messages recovered from the chunk the file was cut in.
    recovered_end : int
        Offset of the end of the last record read whole [bytes].
    problem : str or None
        Why the scan stopped before a footer (None for a complete file).

    """

    path: Path
    size: int = 0
    schemas: dict = field(default_factory=dict)
    channels: dict = field(default_factory=dict)
    messages: list = field(default_factory=list)
    complete: bool = False
    chunks: int = 0
    partial: int = 0
    recovered_end: int = 0
    problem: str = None

    def counts(self):
        """Return channel id -> number of messages recovered."""
        counts = dict.fromkeys(self.channels, 0)
        for channel_id, _, _ in self.messages:
            counts[channel_id] = counts.get(channel_id, 0) + 1
        return counts

    def last_time(self):
        """Return the latest log time of a message recovered [ns] (None without one)."""
        return max((t for _, t, _ in self.messages), default=None)


def _string(data, offset):
    (length,) = struct.unpack_from('<I', data, offset)
    end = offset + 4 + length
    if end > len(data):
        raise struct.error('string beyond its record')
    return bytes(data[offset + 4:end]).decode(), end


def _records(scan, data, start, end, in_chunk):
    """
    Read the records of ``data[start:end]`` into ``scan``; return (offset reached, problem).

    Stops at the first record that does not fit (the cut), at the footer, or at a record
    that does not parse; ``in_chunk``: the records of a chunk (no nested chunk).

    """
    offset = start
    while offset < end:
        if offset + 9 > end:
            return offset, f'cut inside a record header at byte {offset}'
        opcode = data[offset]
        (length,) = struct.unpack_from('<Q', data, offset + 1)
        body, after = offset + 9, offset + 9 + length
        if after > end:
            if opcode == _CHUNK and not in_chunk:
                return offset, _partial_chunk(scan, data, body, end, offset)
            return offset, f'cut inside a record (opcode 0x{opcode:02x}) at byte {offset}'
        try:
            if opcode == _SCHEMA:
                (schema_id,) = struct.unpack_from('<H', data, body)
                name, position = _string(data, body + 2)
                encoding, position = _string(data, position)
                (size,) = struct.unpack_from('<I', data, position)
                text = bytes(data[position + 4:position + 4 + size]).decode()
                scan.schemas[schema_id] = (name, encoding, text)
            elif opcode == _CHANNEL:
                channel_id, schema_id = struct.unpack_from('<HH', data, body)
                topic, position = _string(data, body + 4)
                encoding, position = _string(data, position)
                (size,) = struct.unpack_from('<I', data, position)
                metadata = bytes(data[position + 4:position + 4 + size])
                scan.channels[channel_id] = (topic, schema_id, encoding, metadata)
            elif opcode == _MESSAGE:
                if length < 22:
                    return offset, f'a message record of {length} bytes at byte {offset}'
                channel_id, _, log_time = struct.unpack_from('<HIQ', data, body)
                scan.messages.append((channel_id, log_time, bytes(data[body + 22:after])))
            elif opcode == _CHUNK:
                if in_chunk:
                    return offset, f'a chunk inside a chunk at byte {offset}'
                problem = _chunk(scan, data, body, after)
                if problem is not None:
                    return offset, f'{problem} (chunk at byte {offset})'
                scan.chunks += 1
            elif opcode == _FOOTER and not in_chunk:
                scan.complete = after + len(MAGIC) <= end and \
                    bytes(data[after:after + len(MAGIC)]) == MAGIC
                return after, None if scan.complete else f'no end magic after the footer at ' \
                    f'byte {offset}'
        except (struct.error, UnicodeDecodeError) as error:
            return offset, f'a record (opcode 0x{opcode:02x}) that does not parse at byte ' \
                f'{offset} ({error})'
        offset = after
        if not in_chunk:
            scan.recovered_end = offset
    return offset, None


def _chunk(scan, data, body, after):
    """Read one complete chunk record; return the problem (None: its records read)."""
    _, _, uncompressed_size, crc = struct.unpack_from('<QQQI', data, body)
    compression, position = _string(data, body + 28)
    (size,) = struct.unpack_from('<Q', data, position)
    position += 8
    if position + size > after:
        return 'chunk data beyond its record'
    records = bytes(data[position:position + size])
    if compression == 'zstd':
        try:
            from compression import zstd
        except ImportError:
            from backports import zstd
        try:
            records = zstd.decompress(records)
        except zstd.ZstdError as error:
            return f'zstd data that does not decompress ({error})'
    elif compression == 'lz4':
        from lz4.frame import decompress
        try:
            records = decompress(records)
        except RuntimeError as error:
            return f'lz4 data that does not decompress ({error})'
    elif compression:
        return f'unknown compression {compression!r}'
    if len(records) != uncompressed_size:
        return f'{len(records)} bytes of records, the chunk says {uncompressed_size}'
    if crc and zlib.crc32(records) != crc:
        return 'a CRC that does not match'
    before = len(scan.messages)
    _, problem = _records(scan, records, 0, len(records), in_chunk=True)
    if problem is not None:
        del scan.messages[before:]
        return problem
    return None


def _partial_chunk(scan, data, body, end, offset):
    """Recover the complete records of a chunk the file was cut in; return the problem."""
    problem = f'cut inside a chunk at byte {offset} ({end - offset} bytes of it in the file)'
    try:
        compression, position = _string(data, body + 28)
    except struct.error:
        return problem
    position += 8
    if compression or position > end:
        return problem + (f', {compression} compressed: none of its messages' if compression
                          else '')
    before = len(scan.messages)
    _records(scan, data, position, end, in_chunk=True)
    scan.partial = len(scan.messages) - before
    return problem


def scan_mcap(path):
    """
    Read an MCAP file as a stream, up to its footer or its cut (see :class:`McapScan`).

    Raises
    ------
    RepairError
        Naming the file, when it cannot be read or is no ros2 MCAP file.

    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as error:
        raise RepairError(f'{path}: cannot read it ({error.strerror})') from None
    scan = McapScan(path, size=len(data))
    if len(data) < len(MAGIC) + 9 or data[:len(MAGIC)] != MAGIC:
        raise RepairError(f'{path}: not an MCAP file ({len(data)} bytes'
                          f'{", no MCAP magic" if len(data) >= len(MAGIC) else ""})')
    (length,) = struct.unpack_from('<Q', data, len(MAGIC) + 1)
    start = len(MAGIC) + 9 + length
    if data[len(MAGIC)] != 0x01 or start > len(data):
        raise RepairError(f'{path}: no MCAP header record')
    try:
        profile, _ = _string(data, len(MAGIC) + 9)
    except (struct.error, UnicodeDecodeError):
        profile = None
    if profile != 'ros2':
        raise RepairError(f'{path}: MCAP profile {profile!r}, not ros2')
    scan.recovered_end = start
    _, problem = _records(scan, memoryview(data), start, len(data), in_chunk=False)
    if not scan.complete:
        scan.problem = problem or f'ends at byte {len(data)} without a footer'
    return scan


# Bags ------------------------------------------------------------------------------------

@dataclass
class BagState:
    """
    How a bag's recording ended: read from its ``metadata.yaml`` and its storage file.

    Attributes
    ----------
    storage : Path or None
        The storage file (None: none found).
    metadata : dict or None
        ``rosbag2_bagfile_information`` of ``metadata.yaml`` (None without one).
    cut : bool
        True when the recording did not end cleanly and the bag was not rebuilt yet: no
        ``metadata.yaml``, one saying ``recording``, or an MCAP file without its footer.
    repaired : dict or None
        A bag rebuilt by :func:`reindex`: its ``custom_data`` :data:`CUT_KEY` fields.
    reason : str
        Why it is cut ('' when it is not).

    """

    storage: Path = None
    metadata: dict = None
    cut: bool = False
    repaired: dict = None
    reason: str = ''
    run: str = None     # bringup's verdict on the run (RUN_KEY), None when it gave none


def read_metadata(bag):
    """Return ``rosbag2_bagfile_information`` of ``BAG/metadata.yaml`` (None without one)."""
    import yaml
    path = Path(bag) / 'metadata.yaml'
    if not path.exists():
        return None
    try:
        document = yaml.safe_load(path.read_text())
        return document['rosbag2_bagfile_information']
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        return None


def _mcap_has_footer(path):
    try:
        with open(path, 'rb') as file:
            file.seek(0, 2)
            if file.tell() < 2 * len(MAGIC) + 37:
                return False
            file.seek(-37, 2)
            tail = file.read()
    except OSError:
        return False
    return tail[-8:] == MAGIC and tail[0] == _FOOTER


def bag_state(bag):
    """Return the :class:`BagState` of the bag directory ``bag``."""
    bag = Path(bag)
    metadata = read_metadata(bag)
    state = BagState(metadata=metadata)
    if metadata is not None:
        files = [bag / name for name in metadata.get('relative_file_paths') or []]
        state.storage = files[0] if len(files) == 1 else None
        custom = metadata.get('custom_data') or {}
        state.run = custom.get(RUN_KEY)
        if custom.get(RECORDING_KEY) == CUT:
            import yaml
            state.repaired = yaml.safe_load(custom.get(CUT_KEY) or '{}') or {}
        if custom.get(RECORDING_KEY) == RECORDING:
            state.cut, state.reason = True, 'its metadata.yaml says it was still being recorded'
    else:
        files = sorted(bag.glob('*.mcap'))
        state.storage = files[0] if len(files) == 1 else None
        state.cut, state.reason = bool(files), 'no metadata.yaml'
    storage = state.storage
    if storage is not None and storage.suffix == '.mcap' and storage.exists() \
            and not _mcap_has_footer(storage):
        state.cut = True
        state.reason = '; '.join(r for r in (state.reason, f'{storage.name} has no footer') if r)
    return state


def recovered_connections(scan, metadata=None):
    """
    Return the rosbags connections of a scan's channels, with the messages recovered on each.

    The type hash of a topic is the one ``metadata`` (an early ``metadata.yaml``) gives, else
    the rosbags Jazzy typestore's, else one computed from the schema's definition.

    """
    from rosbags.interfaces import (Connection, ConnectionExtRosbag2, MessageDefinition,
                                    MessageDefinitionFormat)
    from rosbags.rosbag2.storage_mcap import get_qos
    hashes = {}
    for entry in (metadata or {}).get('topics_with_message_count') or []:
        topic = entry.get('topic_metadata') or {}
        if topic.get('type_description_hash'):
            hashes[(topic.get('name'), topic.get('type'))] = topic['type_description_hash']
    counts = scan.counts()
    formats = {'ros2msg': MessageDefinitionFormat.MSG, 'ros2idl': MessageDefinitionFormat.IDL}
    connections = []
    for channel_id, (topic, schema_id, encoding, channel_metadata) in scan.channels.items():
        msgtype, schema_encoding, text = scan.schemas.get(schema_id, ('', '', ''))
        if not msgtype:
            raise RepairError(f'{scan.path}: channel {topic} has no schema (id {schema_id})')
        msgdef = MessageDefinition(formats.get(schema_encoding, MessageDefinitionFormat.NONE),
                                   text)
        digest = hashes.get((topic, msgtype)) or _type_hash(msgtype, msgdef)
        try:
            qos = get_qos(channel_metadata)
        except (ValueError, KeyError, UnicodeDecodeError, struct.error):
            qos = []
        connections.append(Connection(
            channel_id, topic, msgtype, msgdef, digest, counts.get(channel_id, 0),
            ConnectionExtRosbag2(encoding, qos), None))
    return connections


def _type_hash(msgtype, msgdef):
    from rosbags.typesys import get_types_from_msg, get_typestore, Stores
    store = get_typestore(Stores.ROS2_JAZZY)
    if msgtype not in store.fielddefs and msgdef.data:
        try:
            store.register(get_types_from_msg(msgdef.data.split('\n' + '=' * 80)[0], msgtype))
        except Exception:     # noqa: B902 - a definition rosbags cannot parse
            return 'RIHS01_' + '0' * 64
    try:
        return store.hash_rihs01(msgtype)
    except (KeyError, ValueError):
        return 'RIHS01_' + '0' * 64


def cut_summary(scan, connections):
    """Return what a rebuilt bag's ``custom_data`` :data:`CUT_KEY` says about the cut."""
    times = [t for _, t, _ in scan.messages]
    return {'file': scan.path.name, 'problem': scan.problem,
            'messages_recovered': len(scan.messages), 'chunks': scan.chunks,
            'from_cut_chunk': scan.partial,
            'bytes_recovered': scan.recovered_end, 'bytes_in_file': scan.size,
            'first_time_ns': min(times) if times else None,
            'last_time_ns': max(times) if times else None,
            'topics': {c.topic: c.msgcount for c in connections}}


@dataclass
class Reindexed:
    """What :func:`reindex` did: ``repaired`` (False: nothing to do), the scan, the files."""

    repaired: bool
    state: BagState
    scan: McapScan = None
    kept: Path = None
    summary: dict = None


def reindex(bag):
    """
    Rebuild a cut bag: a new MCAP file with summary and index, and ``metadata.yaml``.

    A bag that ended cleanly is left as it is. Otherwise the storage file is scanned
    (:func:`scan_mcap`), every message recovered is written again through the rosbags
    writer (same topics, types, definitions and offered QoS, type hashes from the early
    ``metadata.yaml`` where there is one), ``custom_data`` says ``cut`` and what was
    recovered (:func:`cut_summary`), and the cut file is kept as ``NAME.mcap.cut``.

    Raises
    ------
    RepairError
        Naming the bag or its file and the problem, when nothing can be rebuilt.

    """
    import yaml
    from rosbags.rosbag2 import StoragePlugin, Writer
    bag = Path(bag)
    if not bag.is_dir():
        raise RepairError(f'{bag}: no such bag directory')
    state = bag_state(bag)
    if state.storage is None:
        found = sorted(p.name for p in bag.iterdir())
        raise RepairError(f'{bag}: no single MCAP storage file to repair (holds '
                          f'{", ".join(found) or "nothing"})')
    if not state.cut:
        return Reindexed(False, state)
    scan = scan_mcap(state.storage)
    if not scan.channels:
        raise RepairError(f'{state.storage}: nothing to recover: no channel before the cut '
                          f'({scan.problem}; {scan.size} bytes)')
    connections = recovered_connections(scan, state.metadata)
    summary = cut_summary(scan, connections)
    work = bag.parent / f'.{bag.name}.reindex'
    if work.exists():
        shutil.rmtree(work)
    work.mkdir()
    try:
        writer = Writer(work / bag.name, version=9, storage_plugin=StoragePlugin.MCAP)
        writer.open()
        added = {}
        for connection in connections:
            added[connection.id] = writer.add_connection(
                connection.topic, connection.msgtype, msgdef=connection.msgdef.data,
                rihs01=connection.digest,
                serialization_format=connection.ext.serialization_format,
                offered_qos_profiles=connection.ext.offered_qos_profiles)
        for channel_id, log_time, data in scan.messages:
            writer.write(added[channel_id], log_time, data)
        writer.set_custom_data(RECORDING_KEY, CUT)
        text = yaml.safe_dump(summary, default_flow_style=True, width=1 << 16)
        writer.set_custom_data(CUT_KEY, text.strip())
        writer.close()
        kept = state.storage.with_name(state.storage.name + '.cut')
        state.storage.replace(kept)
        new_storage = work / bag.name / f'{bag.name}.mcap'
        new_storage.replace(bag / new_storage.name)
        (work / bag.name / 'metadata.yaml').replace(bag / 'metadata.yaml')
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return Reindexed(True, state, scan, kept, summary)


# The recorder's metadata -----------------------------------------------------------------

def bag_metadata(writer, recording):
    """
    Return the ``metadata.yaml`` document of an open rosbags writer, as it stands.

    What :meth:`rosbags.rosbag2.Writer.close` writes (counts so far, topics, offered QoS, type
    hashes), with ``custom_data`` :data:`RECORDING_KEY` set to ``recording``.

    """
    from rosbags.rosbag2.metadata import dump_qos_v8, dump_qos_v9
    dump_qos = dump_qos_v9 if writer.version >= 9 else dump_qos_v8
    name = f'{writer.path.name}.{writer.storage_plugin.name.lower()}'.replace('.sqlite3', '.db3')
    count = sum(writer.counts.values())
    start = writer.min_timestamp if count else 0
    duration = max(0, writer.max_timestamp - writer.min_timestamp) if count else 0
    return {'rosbag2_bagfile_information': {
        'version': writer.version,
        'storage_identifier': writer.storage_plugin.name.lower(),
        'relative_file_paths': [name],
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': count,
        'topics_with_message_count': [
            {'topic_metadata': {
                'name': c.topic, 'type': c.msgtype,
                'serialization_format': c.ext.serialization_format,
                'offered_qos_profiles': dump_qos(c.ext.offered_qos_profiles),
                'type_description_hash': c.digest},
             'message_count': writer.counts[c.id]}
            for c in writer.connections],
        'compression_format': '', 'compression_mode': '',
        'files': [{'path': name, 'starting_time': {'nanoseconds_since_epoch': start},
                   'duration': {'nanoseconds': duration}, 'message_count': count}],
        'custom_data': {**writer.custom_data, RECORDING_KEY: recording},
        'ros_distro': 'rosbags'}}


def mark_run(bag, verdict):
    """
    Write bringup's verdict on the run into ``BAG/metadata.yaml`` (``custom_data``).

    ``verdict``: ``'ok'`` or the reason the run cannot be trusted. Returns False when the
    bag has no readable ``metadata.yaml`` (a cut bag: ``suspension reindex`` first).

    """
    import yaml
    path = Path(bag) / 'metadata.yaml'
    try:
        document = yaml.safe_load(path.read_text())
        information = document['rosbag2_bagfile_information']
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        return False
    information['custom_data'] = {**(information.get('custom_data') or {}),
                                  RUN_KEY: str(verdict)}
    partial = path.with_suffix('.yaml.tmp')
    partial.write_text(yaml.safe_dump(document, default_flow_style=False))
    partial.replace(path)
    return True


def write_metadata(writer, recording=RECORDING):
    """Write ``metadata.yaml`` of an open writer (:func:`bag_metadata`), atomically."""
    import yaml
    dumper = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)
    path = writer.path / 'metadata.yaml'
    partial = path.with_suffix('.yaml.tmp')
    partial.write_text(yaml.dump(bag_metadata(writer, recording), Dumper=dumper,
                                 default_flow_style=False))
    partial.replace(path)


def flush_writer(writer):
    """
    Put what an open rosbags writer holds in memory into its file (the kernel's page cache).

    MCAP: the pending chunk is closed (written with its message index) and the file
    flushed, so a process killed after this loses none of it; rosbags alone closes a chunk
    only past 1 MiB. Other storage plugins: nothing (sqlite3 commits only at the close).
    Return the number of bytes the file holds.

    """
    storage = writer.storage
    chunk = getattr(storage, 'chunk', None)
    if chunk is None:
        return 0
    if chunk.bio.tell():
        storage.close_chunk()
    storage.bio.flush()
    return storage.bio.tell()
