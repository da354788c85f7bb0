# Copyright 2026 active_suspension maintainers
# SPDX-License-Identifier: Apache-2.0
"""
Read a rosbag2 bag of the node graph into a run's columns.

The bag is read with the rosbags Reader (MCAP or sqlite3), messages deserialized by
:class:`~active_suspension.ros.deserialize.MessageDecoder`. Topics are found by their
relative name under the vehicle's namespace (``/car1/suspension/state`` for ``--namespace
/car1``). Every column is a time series on the time base of ``suspension/state``: its
``header.stamp`` (the sample time), ``t`` counted from the first one. Another topic's value at
a sample time is the one of its latest message stamped at or before it (the first one before
its first message), so topics sampled at the same instants (the lockstep graph) line up
exactly, whatever their delays in transit.

What is read from where (JointState arrays by joint name; the columns are those of
:mod:`active_suspension.metrics.summary`):

========================  =======================================================
``suspension/state``      joints ``front``, ``center``, ``rear`` (and ``wheel_front``,
                          ``wheel_rear``): position -> ``z_*`` [m], velocity -> ``v_*``
                          [m/s]; joint ``pitch``: position -> ``pitch`` [rad],
                          velocity -> ``pitch_rate`` [rad/s]; joints ``front``,
                          ``rear``: effort -> ``F_road_*``, the true road force under
                          that axle [N]
``road/profile``          ``front``, ``rear``: position -> ``z_road_*`` [m], velocity ->
                          ``v_road_*`` [m/s]
``sensors/road_force``    ``front``, ``rear``: effort -> ``F_road_*`` [N] (the paper's DAQ
                          current sensor) when ``suspension/state`` has no effort
``actuator/state``        ``front``, ``rear``: effort -> ``F_act_*`` [N], the applied force
                          (else ``actuator/command``'s effort, the commanded one)
``sensors/imu``           orientation, angular_velocity.y -> ``pitch``, ``pitch_rate`` when
                          ``suspension/state`` has no pitch joint
========================  =======================================================

What a bag lacks and its columns allow (the acceleration, the deflection, the powers and
the actuator's work) is derived by
:func:`~active_suspension.metrics.summary.complete_columns`, as for every input of a report.
A problem with the bag raises :class:`BagError`; :mod:`active_suspension.report.runs`, which
reads a bag into a run, names the bag in it.

A bag whose recording was cut (a killed recorder: no ``metadata.yaml``, one that says it was
still being recorded, an MCAP file without its footer) is read as
:mod:`active_suspension.report.repair` recovers it, in memory (the bag is left as it is;
``suspension reindex BAG`` rebuilds it on disk); :func:`read_topics` says so in
:attr:`BagSeries.notes`, and :func:`bag_columns` puts that first in its notes, with the time
the run ends.

"""

from pathlib import Path

from active_suspension.report.repair import bag_state, recovered_connections, RepairError
from active_suspension.report.repair import scan_mcap
from active_suspension.ros.deserialize import MessageDecoder
from active_suspension.vehicle import AXLES
import numpy as np

#: Points of the body (and wheels) in ``suspension/state``.
BODY_POINTS = ('front', 'center', 'rear', 'wheel_front', 'wheel_rear')
SENSOR_TOPICS = ('sensors/road_force', 'sensors/suspension', 'sensors/imu')
#: Topics the report reads (relative names).
REPORT_TOPICS = ('suspension/state', 'road/profile', 'sensors/road_force', 'actuator/state',
                 'actuator/command') + SENSOR_TOPICS[1:]


#: How the note on a cut recording begins (:func:`bag_columns`' first note).
CUT_NOTE = 'bag cut'
#: How the note on a run that suspension bringup found untrusted begins.
UNTRUSTED_NOTE = 'run not trusted (suspension bringup):'


class BagError(ValueError):
    """A bag that cannot be read into a run: says what is missing or wrong."""


class BagSeries(dict):
    """
    Relative topic name -> :class:`TopicSeries`, and how the bag's recording ended.

    Attributes
    ----------
    cut : bool
        True for a recording that did not end cleanly (read as recovered, or rebuilt by
        ``suspension reindex``).
    notes : list of str
        What the reader found about the recording (the cut, what was recovered).

    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.cut = False
        self.notes = []


class TopicSeries:
    """
    The messages of one topic: header stamps, recording times, fields by joint.

    Attributes
    ----------
    stamps : ndarray of int64
        ``header.stamp`` of each message [ns].
    received : ndarray of int64
        The bag's timestamp of each message (when the recorder received it) [ns].
    joints : dict of str -> dict of str -> ndarray
        JointState: joint name -> ``'position'``, ``'velocity'``, ``'effort'`` -> values
        (NaN where a message lacks the joint or the array is short).
    imu : dict of str -> ndarray
        Imu: ``'pitch'`` [rad], ``'pitch_rate'`` [rad/s], ``'accel_z'`` [m/s^2].

    """

    def __init__(self, topic, msgtype):
        self.topic = topic
        self.msgtype = msgtype
        self.stamps = np.zeros(0, dtype=np.int64)
        self.received = np.zeros(0, dtype=np.int64)
        self.joints = {}
        self.imu = {}

    def __len__(self):
        return len(self.stamps)

    def value(self, joint, name):
        """Return the field ``name`` of ``joint`` per message, or None when absent."""
        values = self.joints.get(joint, {}).get(name)
        if values is None or np.all(np.isnan(values)):
            return None
        return values


def _stamp_ns(message):
    stamp = message.header.stamp
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _fill_joint_state(series, messages):
    count = len(messages)
    joints = {}
    for k, message in enumerate(messages):
        for j, joint in enumerate(message.name):
            fields = joints.get(joint)
            if fields is None:
                fields = {name: np.full(count, np.nan)
                          for name in ('position', 'velocity', 'effort')}
                joints[joint] = fields
            for name in ('position', 'velocity', 'effort'):
                values = getattr(message, name)
                if j < len(values):
                    fields[name][k] = values[j]
    series.joints = joints


def _fill_imu(series, messages):
    q = np.array([[m.orientation.w, m.orientation.x, m.orientation.y, m.orientation.z]
                  for m in messages], dtype=float).reshape(-1, 4)
    w, x, y, z = q.T
    series.imu = {
        'pitch': np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0)),
        'pitch_rate': np.array([m.angular_velocity.y for m in messages], dtype=float),
        'accel_z': np.array([m.linear_acceleration.z for m in messages], dtype=float),
    }


def _resolve(topics, relative, namespace):
    if relative.startswith('/'):
        return relative if relative in topics else None
    if namespace is not None:
        name = namespace.rstrip('/') + '/' + relative
        return name if name in topics else None
    found = [t for t in topics if t == '/' + relative or t.endswith('/' + relative)]
    if len(found) > 1:
        raise BagError(f'several {relative} topics ({", ".join(sorted(found))}): give the '
                       'namespace of the vehicle to report')
    return found[0] if found else None


def read_topics(path, relative_names=REPORT_TOPICS, namespace=None, decoder=None):
    """
    Read the messages of the named topics of a bag.

    Parameters
    ----------
    path : path
        The bag directory.
    relative_names : sequence of str
        Topics to read, relative to the vehicle's namespace.
    namespace : str, optional
        The vehicle's namespace; needed only when the bag holds several.
    decoder : MessageDecoder, optional
        Deserializer (default: rclpy where installed).

    Returns
    -------
    series : BagSeries
        Relative name -> its messages, for the topics present; whether the recording was
        cut, in its notes.
    counts : dict of str -> int
        Every topic of the bag -> its message count (from the bag's index; of a cut bag,
        the messages recovered).

    """
    from rosbags.rosbag2 import Reader, ReaderError
    decoder = decoder or MessageDecoder()
    series = BagSeries()
    state = bag_state(path)
    if state.cut and state.storage is not None and state.storage.suffix == '.mcap':
        reader = _RecoveredBag(state)
        series.cut = True
        series.notes.append(reader.note())
    else:
        try:
            reader = Reader(Path(path))
            reader.open()
        except (ReaderError, OSError) as error:
            raise BagError(f'cannot read the bag ({error})') from None
        if state.cut:
            series.cut = True
            series.notes.append(f'{CUT_NOTE} ({state.reason}): read as its storage holds it')
        elif state.repaired is not None:
            series.cut = True
            series.notes.append(_repaired_note(state.repaired))
    if state.run not in (None, 'ok'):
        series.notes.append(f'{UNTRUSTED_NOTE} {state.run}')
    try:
        by_topic = {}
        for connection in reader.connections:
            by_topic.setdefault(connection.topic, []).append(connection)
        counts = {topic: sum(c.msgcount for c in conns) for topic, conns in by_topic.items()}
        wanted = {}
        for relative in relative_names:
            topic = _resolve(by_topic, relative, namespace)
            if topic is not None:
                wanted[topic] = relative
        connections = [c for topic in wanted for c in by_topic[topic]]
        messages = {topic: [] for topic in wanted}
        received = {topic: [] for topic in wanted}
        for connection, timestamp, data in reader.messages(connections=connections):
            messages[connection.topic].append(decoder.decode(connection, data))
            received[connection.topic].append(timestamp)
    finally:
        reader.close()
    for topic, relative in wanted.items():
        if not messages[topic]:
            continue
        one = TopicSeries(topic, by_topic[topic][0].msgtype)
        one.stamps = np.array([_stamp_ns(m) for m in messages[topic]], dtype=np.int64)
        one.received = np.array(received[topic], dtype=np.int64)
        if one.msgtype == 'sensor_msgs/msg/JointState':
            _fill_joint_state(one, messages[topic])
        elif one.msgtype == 'sensor_msgs/msg/Imu':
            _fill_imu(one, messages[topic])
        series[relative] = one
    return series, counts


class _RecoveredBag:
    """A cut bag read as :func:`~active_suspension.report.repair.scan_mcap` recovers it."""

    def __init__(self, state):
        try:
            self.scan = scan_mcap(state.storage)
            self.connections = recovered_connections(self.scan, state.metadata)
        except RepairError as error:
            raise BagError(f'a cut bag ({state.reason}) that cannot be read: {error}') from None
        self.state = state

    def note(self):
        """Return the note on the cut: why, where, what was recovered."""
        scan = self.scan
        return (f'{CUT_NOTE} ({self.state.reason}; {scan.problem}): '
                f'{len(scan.messages)} messages of {len(self.connections)} topics recovered '
                f'in memory, {scan.recovered_end} of {scan.size} bytes; the bag is unchanged '
                f'(suspension reindex {self.state.storage.parent} rebuilds it)')

    def messages(self, connections):
        """Yield (connection, bag time [ns], data) of the recovered messages, in file order."""
        by_id = {c.id: c for c in connections}
        for channel_id, log_time, data in self.scan.messages:
            connection = by_id.get(channel_id)
            if connection is not None:
                yield connection, log_time, data

    def close(self):
        """Nothing to close: the scan read the file whole."""


def _repaired_note(summary):
    return (f'{CUT_NOTE}, rebuilt by suspension reindex ({summary.get("problem")}): '
            f'{summary.get("messages_recovered")} messages recovered from '
            f'{summary.get("file")}')


def _hold(series_stamps, values, base_stamps):
    """Sample ``values`` (at ``series_stamps``) at ``base_stamps``: latest at or before."""
    order = np.argsort(series_stamps, kind='stable')
    stamps, values = series_stamps[order], values[order]
    index = np.searchsorted(stamps, base_stamps, side='right') - 1
    return values[np.clip(index, 0, len(stamps) - 1)]


def bag_columns(series):
    """
    Build a run's columns from the topics of a bag (see the module's description).

    Returns
    -------
    columns : dict of str -> ndarray
    notes : list of str
        Where columns came from when not from ``suspension/state``, what was missing.

    Raises
    ------
    BagError
        Without ``suspension/state`` holding ``front`` and ``rear``.

    """
    state = series.get('suspension/state')
    if state is None:
        raise BagError('no suspension/state messages: nothing to report')
    order = np.argsort(state.stamps, kind='stable')
    stamps = state.stamps[order]
    keep = np.concatenate(([True], np.diff(stamps) > 0))  # a repeated sample counts once
    rows, stamps = order[keep], stamps[keep]
    notes = list(getattr(series, 'notes', []))
    if getattr(series, 'cut', False):
        notes[0] += (f'; suspension/state ends at t = {(stamps[-1] - stamps[0]) / 1e9:.3f} s '
                     f'({len(rows)} samples)')
    if len(rows) < len(state):
        notes.append(f'suspension/state: {len(state) - len(rows)} repeated stamps dropped')
    columns = {'t': (stamps - stamps[0]) / 1e9}
    for point in BODY_POINTS:
        for field, prefix in (('position', 'z'), ('velocity', 'v')):
            values = state.value(point, field)
            if values is not None:
                columns[f'{prefix}_{point}'] = values[rows]
    if 'z_front' not in columns or 'z_rear' not in columns:
        raise BagError('suspension/state has no front and rear joints (position)')
    if state.value('pitch', 'position') is not None:
        columns['pitch'] = state.value('pitch', 'position')[rows]
        rate = state.value('pitch', 'velocity')
        if rate is not None:
            columns['pitch_rate'] = rate[rows]
    elif 'sensors/imu' in series and series['sensors/imu'].imu:
        imu = series['sensors/imu']
        columns['pitch'] = _hold(imu.stamps, imu.imu['pitch'], stamps)
        columns['pitch_rate'] = _hold(imu.stamps, imu.imu['pitch_rate'], stamps)
        notes.append('pitch from sensors/imu (a measurement: noise as configured)')
    _add_axle_fields(columns, series, stamps, 'road/profile',
                     (('position', 'z_road'), ('velocity', 'v_road')), notes)
    truth = {axle: state.value(axle, 'effort') for axle in AXLES}
    if all(values is not None for values in truth.values()):
        for axle, values in truth.items():
            columns[f'F_road_{axle}'] = values[rows]
    elif _add_axle_fields(columns, series, stamps, 'sensors/road_force',
                          (('effort', 'F_road'),), notes):
        notes.append('road force from sensors/road_force (a measurement: noise as configured)')
    if not _add_axle_fields(columns, series, stamps, 'actuator/state',
                            (('effort', 'F_act'),), notes):
        if _add_axle_fields(columns, series, stamps, 'actuator/command',
                            (('effort', 'F_act'),), notes):
            notes.append('actuator force: the commanded one (no actuator/state)')
    return columns, notes


def _add_axle_fields(columns, series, stamps, topic, fields, notes):
    one = series.get(topic)
    if one is None:
        return False
    added = False
    for axle in AXLES:
        for field, prefix in fields:
            values = one.value(axle, field)
            if values is not None:
                columns[f'{prefix}_{axle}'] = _hold(one.stamps, values, stamps)
                added = True
    if not added:
        notes.append(f'{topic}: no front/rear {", ".join(f for f, _ in fields)}')
    return added


def loop_latency(series):
    """
    Measure the loop latency of a bag's run from the stamps of ``actuator/command``.

    A command carries the stamp of the measurement it was computed from, so for each command
    the sensor messages with the same stamp are the measurement it answers.

    Returns
    -------
    dict or None
        None without ``actuator/command`` or sensor topics; otherwise, in seconds of the
        recording's clock (simulated time for a recorder with ``use_sim_time``):
        ``sensor_to_command``: statistics (``count``, ``mean``, ``median``, ``p99``,
        ``max``) of the recording time of a command minus that of the sensor message it
        answers (what the estimator and the controller add, plus transport);
        ``stamp_to_command``: of the recording time of a command minus its stamp (the age of
        the measurement when the command arrives: sensing, processing and transport);
        ``sensor_topic``: the sensor topic used.

    """
    command = series.get('actuator/command')
    sensor_topic = next((t for t in SENSOR_TOPICS if t in series), None)
    if command is None or sensor_topic is None:
        return None
    sensor = series[sensor_topic]
    first_received = {}
    for stamp, received in zip(sensor.stamps.tolist(), sensor.received.tolist()):
        first_received.setdefault(stamp, received)
    answered = [(received - first_received[stamp])
                for stamp, received in zip(command.stamps.tolist(), command.received.tolist())
                if stamp in first_received]
    age = (command.received - command.stamps) / 1e9
    return {'sensor_topic': sensor_topic,
            'sensor_to_command': _statistics(np.array(answered, dtype=float) / 1e9),
            'stamp_to_command': _statistics(age)}


def _statistics(values):
    if len(values) == 0:
        return {'count': 0}
    return {'count': int(len(values)), 'mean': float(np.mean(values)),
            'median': float(np.median(values)), 'p99': float(np.percentile(values, 99)),
            'max': float(np.max(values))}
